// How long the browser app's 3D view takes to open on a large result: the NiftySim case's
// view surface (95,865 tets; `mammasim run examples/niftysim_compression.json --out DIR`
// writes DIR/view.bin, the bytes the service serves at /mesh?format=view), served in place of
// a small job's, so the page's own code fetches, decodes, builds and draws it.
//
//   node benches/web_view.mjs DIR/view.bin [runs]
//
// Needs web/node_modules (cd web && npm ci), Debian's chromium and the built binary
// (MAMMASIM_BIN, default target/release/mammasim, else target/debug/mammasim). Prints, per
// run, the time from navigation to the first frame of the view and the app's own measure
// (fetch + decode + geometry + first render), then their medians.
import { spawn } from 'node:child_process';
import { existsSync, mkdtempSync, readFileSync, rmSync } from 'node:fs';
import { tmpdir } from 'node:os';
import { join } from 'node:path';
import { fileURLToPath } from 'node:url';

const root = fileURLToPath(new URL('../', import.meta.url));
const { chromium } = await import(join(root, 'web/node_modules/playwright-core/index.mjs'));
const [viewPath, runsArg] = process.argv.slice(2);
if (!viewPath) throw new Error('usage: node benches/web_view.mjs DIR/view.bin [runs]');
const view = readFileSync(viewPath);
const runs = Number(runsArg || 5);
const bin = process.env.MAMMASIM_BIN || [join(root, 'target/release/mammasim'), join(root, 'target/debug/mammasim')].find(existsSync);
const port = 18700 + Math.floor(Math.random() * 100);
const data = mkdtempSync(join(tmpdir(), 'mammasim-bench-'));
const server = spawn(bin, ['serve', '--bind', `127.0.0.1:${port}`, '--data-dir', data, '--workers', '1'], { stdio: 'ignore' });
const url = `http://127.0.0.1:${port}`;
try {
  for (let i = 0; ; i++) {
    try {
      if ((await fetch(`${url}/healthz`)).ok) break;
    } catch {
      if (i > 600) throw new Error('the service did not start');
      await new Promise((r) => setTimeout(r, 100));
    }
  }
  const spec = { kind: 'static', mesh: 'phantom_coarse', materials: { breast: { model: 'neo_hookean', c10_kpa: 0.54, nu: 0.495 }, chestwall: { model: 'neo_hookean', c10_kpa: 5, nu: 0.495 } }, gravity_m_s2: [0, -9.81, 0], fixed: ['posterior'], steps: 1 };
  const { id } = await (await fetch(`${url}/v1/jobs`, { method: 'POST', headers: { 'Content-Type': 'application/json' }, body: JSON.stringify(spec) })).json();
  while ((await (await fetch(`${url}/v1/jobs/${id}`)).json()).status !== 'succeeded') await new Promise((r) => setTimeout(r, 200));
  const browser = await chromium.launch({ executablePath: process.env.CHROMIUM || '/usr/bin/chromium', args: ['--use-angle=swiftshader', '--enable-unsafe-swiftshader', '--no-sandbox'] });
  const wall = [];
  const own = [];
  for (let r = 0; r < runs; r++) {
    const page = await browser.newPage({ viewport: { width: 1280, height: 800 } });
    await page.route(/\/mesh\?format=view$/, (route) => route.fulfill({ status: 200, contentType: 'application/vnd.mammasim.view', body: view }));
    const t0 = Date.now();
    await page.goto(`${url}/#/jobs/${id}`);
    await page.waitForFunction(() => document.getElementById('view3d-time')?.dataset.ms, null, { timeout: 60000 });
    wall.push(Date.now() - t0);
    own.push(Number(await page.evaluate(() => document.getElementById('view3d-time').dataset.ms)));
    const text = await page.textContent('#view3d-time');
    console.log(`run ${r + 1}: ${wall[r]} ms from navigation, ${Math.round(own[r])} ms in the view (${text})`);
    await page.close();
  }
  await browser.close();
  const median = (a) => [...a].sort((x, y) => x - y)[Math.floor(a.length / 2)];
  console.log(`median: ${median(wall)} ms from navigation to the first frame, ${Math.round(median(own))} ms in the view; ${(view.length / 1e6).toFixed(1)} MB view surface`);
} finally {
  server.kill('SIGKILL');
  rmSync(data, { recursive: true, force: true });
}
