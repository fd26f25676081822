// End-to-end tests of the browser app: the `mammasim` binary that `cargo test` built serves
// it, Debian's chromium (`apt-get install -y chromium`) runs it, playwright-core drives it.
// Run from web/: `npm ci && npm run e2e` (MAMMASIM_BIN, CHROMIUM and MAMMASIM_SCREENSHOTS
// override the binary, the browser and where screenshots go).
import { after, before, describe, test } from 'node:test';
import assert from 'node:assert/strict';
import { spawn } from 'node:child_process';
import { mkdirSync, mkdtempSync, readFileSync, rmSync, writeFileSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';
import { chromium } from 'playwright-core';

const root = fileURLToPath(new URL('../../', import.meta.url));
const bin = process.env.MAMMASIM_BIN || join(process.env.CARGO_TARGET_DIR || join(root, 'target'), 'debug', 'mammasim');
const browserPath = process.env.CHROMIUM || '/usr/bin/chromium';
const shots = process.env.MAMMASIM_SCREENSHOTS || mkdtempSync(join(tmpdir(), 'mammasim-shots-'));
mkdirSync(shots, { recursive: true });

const DESKTOP = { width: 1280, height: 800 };
const PHONE = { width: 390, height: 844 };

/** A `mammasim serve` on a fresh data folder and a free port, with `config` (TOML) if given. */
async function startServer({ port, config } = {}) {
  const data = mkdtempSync(join(tmpdir(), 'mammasim-web-'));
  const args = ['serve', '--bind', `127.0.0.1:${port}`, '--data-dir', data, '--workers', '1'];
  if (config) {
    writeFileSync(join(data, 'config.toml'), config);
    args.push('--config', join(data, 'config.toml'));
  }
  const proc = spawn(bin, args, { stdio: ['ignore', 'ignore', 'pipe'] });
  let log = '';
  proc.stderr.on('data', (d) => {
    log += d;
  });
  const url = `http://127.0.0.1:${port}`;
  for (let i = 0; i < 600; i++) {
    try {
      const r = await fetch(`${url}/healthz`);
      if (r.ok) return { url, proc, data, log: () => log };
    } catch {
      /* not yet */
    }
    await new Promise((r) => setTimeout(r, 100));
  }
  proc.kill();
  throw new Error(`the service did not start: ${log}`);
}

function stopServer(s) {
  if (!s) return;
  s.proc.kill('SIGKILL');
  rmSync(s.data, { recursive: true, force: true });
}

/** Pixels of a canvas that differ from its most common colour (read back in the page). */
async function paintedPixels(page, selector) {
  return page.evaluate((sel) => {
    const src = document.querySelector(sel);
    if (!src) return -1;
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    const key = (i) => `${px[i]},${px[i + 1]},${px[i + 2]},${px[i + 3]}`;
    const counts = new Map();
    for (let i = 0; i < px.length; i += 4 * 97) counts.set(key(i), (counts.get(key(i)) || 0) + 1);
    const background = [...counts.entries()].sort((a, b) => b[1] - a[1])[0][0];
    let painted = 0;
    for (let i = 0; i < px.length; i += 4) if (key(i) !== background) painted++;
    return painted;
  }, selector);
}

/** Pixels of a canvas that are clearly red (the lesion), read back in the page. */
async function redPixels(page, selector) {
  return page.evaluate((sel) => {
    const src = document.querySelector(sel);
    const c = document.createElement('canvas');
    c.width = src.width;
    c.height = src.height;
    const ctx = c.getContext('2d');
    ctx.drawImage(src, 0, 0);
    const px = ctx.getImageData(0, 0, c.width, c.height).data;
    let red = 0;
    for (let i = 0; i < px.length; i += 4) if (px[i] > px[i + 1] + 60 && px[i] > px[i + 2] + 60) red++;
    return red;
  }, selector);
}

async function noHorizontalScroll(page) {
  return page.evaluate(() => ({
    scrollWidth: document.documentElement.scrollWidth,
    innerWidth: window.innerWidth,
  }));
}

describe('the browser app', { concurrency: false }, () => {
  let server;
  let browser;
  let page;
  let meshId;
  let jobId;
  const api = (path, init) => fetch(`${server.url}${path}`, init);

  before(async () => {
    server = await startServer({ port: 18300 + Math.floor(Math.random() * 500) });
    browser = await chromium.launch({ executablePath: browserPath, args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-sandbox'] });
    page = await browser.newPage({ viewport: DESKTOP });
    page.on('pageerror', (e) => console.error('page error:', e));
  });

  after(async () => {
    await browser?.close();
    stopServer(server);
  });

  test('the app is served at / with its libraries', async () => {
    const r = await api('/');
    assert.equal(r.status, 200);
    assert.match(r.headers.get('content-type'), /text\/html/);
    const three = await api('/app/vendor/three.module.js');
    assert.equal(three.status, 200);
    assert.match(three.headers.get('content-type'), /javascript/);
    assert.equal((await api('/app/no-such-file.js')).status, 404);
    await page.goto(server.url);
    await page.waitForSelector('#job-list');
    assert.equal(await page.textContent('main h2'), 'Jobs');
  });

  test('a coarse phantom generated from the form is a subject with its summary', async () => {
    await page.goto(`${server.url}/#/subjects`);
    await page.waitForSelector('#phantom-form');
    await page.fill('#phantom-form [name=edge_mm]', '20');
    await page.check('#phantom-form [name=coarse]');
    await page.fill('#phantom-form [name=name]', 'coarse test phantom');
    await page.click('#phantom-form button[type=submit]');
    await page.waitForSelector('#mesh-list article.mesh', { timeout: 60000 });
    const { meshes } = await (await api('/v1/meshes')).json();
    assert.equal(meshes.length, 1);
    assert.equal(meshes[0].name, 'coarse test phantom');
    assert.ok(meshes[0].tets > 100, `a phantom has tets: ${JSON.stringify(meshes[0])}`);
    meshId = meshes[0].id;
    const card = await page.textContent(`#mesh-list article[data-id="${meshId}"]`);
    assert.match(card, new RegExp(String(meshes[0].tets)));
    await page.screenshot({ path: join(shots, 'subjects.png'), fullPage: true });
  });

  test('a mesh file chosen in the drop zone is uploaded', async () => {
    await page.goto(`${server.url}/#/subjects`);
    await page.waitForSelector('.drop-zone input[type=file]', { state: 'attached' });
    await page.setInputFiles('.drop-zone input[type=file]', join(root, 'tests/data/box.msh41.msh'));
    await page.waitForFunction(() => document.querySelectorAll('#mesh-list article.mesh').length === 2, null, { timeout: 30000 });
    const { meshes } = await (await api('/v1/meshes')).json();
    assert.ok(meshes.some((m) => m.name === 'box.msh41.msh' && m.tets > 0));
  });

  test('a static job: the progress bar moves, the job finishes, a curve and the 3D view are drawn', async () => {
    await page.goto(`${server.url}/#/new?kind=static`);
    await page.waitForSelector('#job-form');
    await page.selectOption('[data-pointer="/mesh"]', `id:${meshId}`);
    await page.fill('[data-pointer="/steps"]', '8');
    // every value the bar takes, from its attribute changes
    await page.evaluate(() => {
      window.progressSeen = [];
      new MutationObserver(() => {
        const bar = document.getElementById('job-progress');
        if (bar) window.progressSeen.push(Number(bar.value));
      }).observe(document.body, { subtree: true, childList: true, attributes: true, attributeFilter: ['value'] });
    });
    await page.click('#job-form button[type=submit]');
    await page.waitForURL(/#\/jobs\/[0-9a-f-]+$/);
    jobId = page.url().split('/').pop();
    await page.waitForSelector('#job-status .badge.succeeded', { timeout: 240000 });
    const seen = await page.evaluate(() => window.progressSeen);
    const between = seen.filter((v) => v > 0 && v < 100);
    assert.ok(between.length >= 1, `the bar took no value between 0 and 100: ${JSON.stringify(seen)}`);
    assert.ok(new Set(seen).size >= 3, `the bar did not move: ${JSON.stringify(seen)}`);
    await page.waitForSelector('figure.plot canvas');
    assert.ok((await paintedPixels(page, 'figure.plot canvas')) > 200, 'the residual plot is blank');
    await page.waitForSelector('#view3d-time', { state: 'attached' });
    await page.waitForFunction(() => document.getElementById('view3d-time').textContent.includes('opened'), null, { timeout: 30000 });
    const painted = await paintedPixels(page, '.view3d canvas');
    assert.ok(painted > 5000, `the 3D view is blank (${painted} pixels painted)`);
    assert.match(await page.textContent('.colour-bar-title'), /displacement \(mm\)/);
    await page.selectOption('#view-field', 'von_mises_kpa');
    assert.match(await page.textContent('.colour-bar-title'), /von Mises stress \(kPa\)/);
    await page.check('#view-undeformed');
    await page.screenshot({ path: join(shots, 'result.png'), fullPage: true });
  });

  test("a compression job's 3D view carries the lesion as a second part", async () => {
    const spec = readFileSync(join(root, 'examples/compression_embedded.json'), 'utf8');
    const r = await api('/v1/jobs', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: spec });
    assert.equal(r.status, 202);
    const { id } = await r.json();
    await page.goto(`${server.url}/#/jobs/${id}`);
    await page.waitForSelector('#job-status .badge.succeeded', { timeout: 240000 });
    await page.waitForFunction(() => document.getElementById('view3d-time')?.textContent.includes('opened'), null, { timeout: 30000 });
    assert.deepEqual(await page.evaluate(() => window.mammasimViewer.parts.map((p) => p.name)), ['breast', 'lesion']);
    assert.ok((await paintedPixels(page, '.view3d canvas')) > 5000, 'the 3D view is blank');
    const red = await redPixels(page, '.view3d canvas');
    await page.uncheck('#view-part-lesion');
    const without = await redPixels(page, '.view3d canvas');
    assert.ok(red > 50 && without < red / 10, `the lesion (red) shows through the skin: ${red} red pixels, ${without} without it`);
    await page.check('#view-part-lesion');
    assert.match(await page.textContent('#result'), /centroid after/);
    await page.screenshot({ path: join(shots, 'result-compression.png'), fullPage: true });
  });

  test('a calibration from the form: the RMSE curve with its interval shaded, dL and trajectories', async () => {
    await page.goto(`${server.url}/#/new?kind=calibrate`);
    await page.waitForSelector('#job-form');
    // a quicker search than the defaults: a wider golden-section tolerance, coarser refinement
    await page.fill('[data-pointer="/settings/epsilon"]', '6');
    await page.fill('[data-pointer="/settings/refinement_step"]', '0.5');
    await page.click('#job-form button[type=submit]');
    await page.waitForURL(/#\/jobs\/[0-9a-f-]+$/);
    const id = page.url().split('/').pop();
    await page.waitForSelector('#job-status .badge.succeeded', { timeout: 600000 });
    await page.waitForFunction(() => document.querySelectorAll('figure.plot canvas').length >= 4, null, { timeout: 30000 });
    const doc = await (await api(`/v1/jobs/${id}/result`)).json();
    const [lo, hi] = doc.uncertainty.interval;
    const titles = await page.$$eval('figure.plot figcaption', (c) => c.map((x) => x.textContent));
    assert.ok(titles.includes('Eq. 19 RMSE against α'), titles.join('; '));
    assert.ok(titles.includes('Nipple distance change against lean angle'), titles.join('; '));
    assert.ok(titles.some((t) => t.includes('nipple in the body frame')), titles.join('; '));
    const note = await page.textContent('.plot-note');
    const shown = (note.match(/-?\d+\.\d+/g) || []).map(Number);
    assert.ok(note.includes('confidence interval') && shown.length === 2, note);
    assert.ok(Math.abs(shown[0] - lo) < 1e-3 && Math.abs(shown[1] - hi) < 1e-3, `${note} vs [${lo}, ${hi}]`);
    // the shaded band: pixels of its fill inside the plot between lo and hi
    const shaded = await page.evaluate(() => {
      const c = document.querySelector('figure.plot canvas');
      const px = c.getContext('2d').getImageData(0, 0, c.width, c.height).data;
      let n = 0;
      for (let i = 0; i < px.length; i += 4) if (px[i + 3] > 0 && px[i + 2] > px[i] + 10 && px[i + 3] < 80) n++;
      return n;
    });
    assert.ok(shaded > 500, `no shaded interval (${shaded} pixels)`);
    for (let k = 0; k < 4; k++) assert.ok((await paintedPixels(page, `figure.plot:nth-of-type(${k + 1}) canvas`)) > 200, `plot ${k + 1} is blank`);
    assert.match(await page.textContent('#result'), new RegExp(`best α\\s*${doc.best_alpha.toFixed(2)}`));
    await page.screenshot({ path: join(shots, 'result-calibrate.png'), fullPage: true });
  });

  test('an implant job from the form: each pocket reaches its volume, the pressure-volume curve is drawn', async () => {
    await page.goto(`${server.url}/#/new?kind=implant`);
    await page.waitForSelector('#job-form');
    await page.fill('[data-pointer="/implants/0/volume_ml"]', '120');
    await page.fill('[data-pointer="/implants/1/volume_ml"]', '120');
    await page.click('#job-form button[type=submit]');
    await page.waitForURL(/#\/jobs\/[0-9a-f-]+$/);
    const id = page.url().split('/').pop();
    await page.waitForSelector('#job-status .badge.succeeded', { timeout: 300000 });
    const doc = await (await api(`/v1/jobs/${id}/result`)).json();
    assert.equal(doc.kind, 'implant');
    for (const p of doc.pockets) assert.ok(Math.abs(p.volume_ml - 120) < 0.6, `${p.name}: ${p.volume_ml} mL`);
    await page.waitForFunction(() => [...document.querySelectorAll('figure.plot figcaption')].some((c) => c.textContent.includes('pressure against volume')), null, { timeout: 30000 });
    assert.match(await page.textContent('#result'), /Pockets/);
    // the implants set in (the default solid fill): their table and their part in the view
    assert.equal(doc.implants.length, 2);
    assert.match(await page.textContent('#result'), /Implants \(set in and settled\)/);
    await page.waitForFunction(() => document.getElementById('view3d-time')?.textContent.includes('opened'), null, { timeout: 30000 });
    assert.deepEqual(await page.evaluate(() => window.mammasimViewer.parts.map((p) => p.name)), ['breast', 'implant']);
    assert.ok(await page.isChecked('#view-part-implant'));
    await page.screenshot({ path: join(shots, 'result-implant.png'), fullPage: true });
    // a volume the API refuses is shown at its field
    await page.goto(`${server.url}/#/new?kind=implant`);
    await page.waitForSelector('#job-form');
    await page.fill('[data-pointer="/implants/0/volume_ml"]', '-5');
    await page.click('#job-form button[type=submit]');
    const slot = page.locator('label.field:has([data-pointer="/implants/0/volume_ml"]) .error');
    await slot.waitFor({ state: 'visible' });
    assert.match(await slot.textContent(), /not an implant's volume/);
  });

  test('the downloaded JSON result is the API result', async () => {
    await page.goto(`${server.url}/#/jobs/${jobId}`);
    await page.waitForSelector('button[data-download$="result.json"]');
    const [download] = await Promise.all([page.waitForEvent('download'), page.click('button[data-download$="result.json"]')]);
    const file = await download.path();
    const downloaded = JSON.parse(readFileSync(file, 'utf8'));
    const served = await (await api(`/v1/jobs/${jobId}/result`)).json();
    assert.deepEqual(downloaded, served);
    assert.equal(downloaded.kind, 'static');
    const [vtu] = await Promise.all([page.waitForEvent('download'), page.click('button[data-download="deformed.vtu"]')]);
    assert.match(readFileSync(await vtu.path(), 'utf8').slice(0, 200), /VTKFile/);
  });

  test("nu = 0.7 shows the API's message next to the nu field", async () => {
    await page.goto(`${server.url}/#/new?kind=static`);
    await page.waitForSelector('#job-form');
    await page.fill('[data-pointer="/materials/breast/nu"]', '0.7');
    const spec = JSON.parse(await page.inputValue('#spec-json'));
    const answer = await api('/v1/jobs', { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(spec) });
    assert.equal(answer.status, 422);
    const problem = await answer.json();
    assert.equal(problem.pointer, '/materials/breast/nu');
    await page.click('#job-form button[type=submit]');
    const slot = page.locator('label.field:has([data-pointer="/materials/breast/nu"]) .error');
    await slot.waitFor({ state: 'visible' });
    assert.equal(await slot.textContent(), problem.detail);
    await page.screenshot({ path: join(shots, 'new-job-error.png'), fullPage: true });
  });

  test('a running job is cancelled from its page', async () => {
    await page.goto(`${server.url}/#/new?kind=calibrate`);
    await page.waitForSelector('#job-form');
    await page.click('#job-form button[type=submit]');
    await page.waitForURL(/#\/jobs\/[0-9a-f-]+$/);
    const id = page.url().split('/').pop();
    await page.waitForSelector('#job-status .badge.running', { timeout: 60000 });
    await page.screenshot({ path: join(shots, 'job-running.png'), fullPage: true });
    await page.click('#job-cancel');
    await page.waitForSelector('#job-status .badge.cancelled', { timeout: 120000 });
    const row = await (await api(`/v1/jobs/${id}`)).json();
    assert.equal(row.status, 'cancelled');
  });

  test('the job list shows the jobs with their progress', async () => {
    await page.goto(`${server.url}/#/jobs`);
    await page.waitForSelector(`#job-list tr[data-id="${jobId}"] .badge.succeeded`);
    assert.equal(await page.locator(`#progress-${jobId}`).getAttribute('value'), '100');
    await page.screenshot({ path: join(shots, 'jobs.png'), fullPage: true });
  });

  test('every page fits a 1280 px and a 390 px wide window', async () => {
    for (const [name, viewport] of [['desktop', DESKTOP], ['phone', PHONE]]) {
      await page.setViewportSize(viewport);
      for (const path of ['#/jobs', '#/subjects', '#/traces', '#/new?kind=static', '#/new?kind=compression', '#/new?kind=calibrate', '#/new?kind=bra_fit', '#/new?kind=implant', `#/jobs/${jobId}`]) {
        await page.goto(`${server.url}/${path}`);
        await page.waitForSelector('main h2');
        if (path.startsWith('#/jobs/')) await page.waitForFunction(() => document.getElementById('view3d-time')?.textContent.includes('opened'), null, { timeout: 30000 });
        const { scrollWidth, innerWidth } = await noHorizontalScroll(page);
        assert.ok(scrollWidth <= innerWidth, `${path} at ${name}: scrollWidth ${scrollWidth} > innerWidth ${innerWidth}`);
      }
      if (name === 'phone') await page.screenshot({ path: join(shots, 'result-phone.png'), fullPage: true });
    }
    await page.setViewportSize(DESKTOP);
    await page.goto(`${server.url}/#/new?kind=static`);
    await page.waitForSelector('#job-form');
    await page.screenshot({ path: join(shots, 'new-job.png'), fullPage: true });
  });
});

describe('the app on a server with API keys', { concurrency: false }, () => {
  let server;
  let browser;

  before(async () => {
    server = await startServer({
      port: 18900 + Math.floor(Math.random() * 90),
      config: '[[api_keys]]\nkey = "web-test-key-1"\ntenant = "lab"\n',
    });
    browser = await chromium.launch({ executablePath: browserPath, args: ['--no-sandbox'] });
  });

  after(async () => {
    await browser?.close();
    stopServer(server);
  });

  test('a 401 asks for the key; with it the pages load, and the key stays in the session', async () => {
    const page = await browser.newPage({ viewport: DESKTOP });
    await page.goto(server.url);
    const banner = page.locator('#banner');
    await banner.waitFor({ state: 'visible' });
    assert.match(await banner.textContent(), /needs an API key \(401\)/);
    await page.fill('#api-key', 'wrong-key-123');
    await page.click('#api-key-form button');
    await page.waitForFunction(() => document.getElementById('banner').textContent.includes('refused'));
    await page.fill('#api-key', 'web-test-key-1');
    await page.click('#api-key-form button');
    await page.waitForSelector('#job-list');
    assert.equal(await banner.isVisible(), false);
    await page.goto(`${server.url}/#/subjects`);
    await page.waitForSelector('#phantom-form');
    assert.equal(await banner.isVisible(), false);
    assert.equal(await page.evaluate(() => sessionStorage.getItem('mammasim.api_key')), 'web-test-key-1');
    await page.close();
  });
});
