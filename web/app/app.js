// mammasim in the browser: subjects, traces, new jobs, the job list with live progress, and
// a result page per job kind. Every request goes to the public /v1 API (api.js).
import { api, apiKey, ApiError, onUnauthorized, saveBlob, setApiKey, streamEvents } from './api.js';
import { facts, fmt, h, table, tableByName } from './dom.js';
import { buildSpec, fieldValue, KINDS } from './jobforms.js';
import { linePlot } from './plots.js';

/** The built-in subjects a job can name (crates/jobs/src/builtin.rs). */
const BUILTINS = {
  phantom: 'torso phantom, band 80 cm, cup C, regular mesh',
  phantom_coarse: 'torso phantom, coarse mesh (fast)',
  breast_on_slab: 'one breast on a slab',
  twin_breasts_on_slab: 'two breasts on a slab',
  lesion_phantom: 'breast with a conformal lesion',
  lesion_phantom_host: 'breast that hosts an embedded lesion',
  lesion_phantom_lesion: 'the embedded lesion',
};
const MESH_FORMATS = { msh: 'msh', vtu: 'vtu', vtk: 'vtk', inp: 'inp', json: 'json' };
const TERMINAL = ['succeeded', 'failed', 'cancelled'];

const main = document.getElementById('main');
const banner = document.getElementById('banner');
let pageAbort = new AbortController();

function showBanner(text, kind = 'error') {
  banner.textContent = text;
  banner.className = `banner ${kind}`;
  banner.hidden = !text;
}

onUnauthorized(() => {
  showBanner(
    apiKey()
      ? 'The API key was refused (401). Enter a valid key under "API key".'
      : 'This server needs an API key (401). Enter it under "API key" at the top.',
  );
  const key = document.getElementById('api-key');
  key.closest('details').open = true;
  key.focus();
});

function problemText(err) {
  if (err instanceof ApiError) {
    const p = err.problem;
    return `${p.title || 'error'} (${err.status}): ${p.detail || ''}`;
  }
  return String(err && err.message ? err.message : err);
}

function fail(err) {
  if (err && err.name === 'AbortError') return;
  if (err instanceof ApiError && err.status === 401) return;
  showBanner(problemText(err));
}

// --- API key -------------------------------------------------------------------------------

const keyInput = document.getElementById('api-key');
keyInput.value = apiKey();
document.getElementById('api-key-form').addEventListener('submit', (e) => {
  e.preventDefault();
  setApiKey(keyInput.value.trim());
  keyInput.closest('details').open = false;
  showBanner('');
  route();
});

// --- routing -------------------------------------------------------------------------------

function route() {
  pageAbort.abort();
  pageAbort = new AbortController();
  const signal = pageAbort.signal;
  const [path, query] = (location.hash.slice(1) || '/jobs').split('?');
  const params = new URLSearchParams(query || '');
  const parts = path.split('/').filter(Boolean);
  for (const a of document.querySelectorAll('nav a')) a.classList.toggle('active', a.getAttribute('href') === `#/${parts[0] || 'jobs'}`);
  main.replaceChildren();
  const page = {
    subjects: () => subjectsPage(signal),
    traces: () => tracesPage(signal),
    new: () => newJobPage(params.get('kind') || 'static', signal),
    jobs: () => (parts[1] ? jobPage(parts[1], signal) : jobsPage(signal)),
  }[parts[0] || 'jobs'];
  (page || (() => main.append(h('p', {}, 'No such page.'))))().catch(fail);
}
window.addEventListener('hashchange', () => {
  showBanner('');
  route();
});

// --- uploads -------------------------------------------------------------------------------

/** A drop zone with a file button: `onFile(file)` for each file dropped or chosen. */
function dropZone(text, accept, onFile) {
  const input = h('input', { type: 'file', accept, multiple: true, class: 'visually-hidden', 'aria-label': text });
  const zone = h('label', { class: 'drop-zone' }, input, h('span', {}, text));
  input.addEventListener('change', () => [...input.files].forEach(onFile));
  zone.addEventListener('dragover', (e) => {
    e.preventDefault();
    zone.classList.add('over');
  });
  zone.addEventListener('dragleave', () => zone.classList.remove('over'));
  zone.addEventListener('drop', (e) => {
    e.preventDefault();
    zone.classList.remove('over');
    [...e.dataTransfer.files].forEach(onFile);
  });
  return zone;
}

function extension(name) {
  return name.toLowerCase().split('.').pop();
}

// --- subjects ------------------------------------------------------------------------------

function meshSummary(m) {
  const q = m.quality || {};
  return h(
    'div',
    { class: 'summary' },
    facts([
      ['nodes', fmt(m.nodes ?? m.n_nodes)],
      ['tets', fmt(m.tets ?? m.n_tets)],
      ['source', m.source_format],
      ['regions', (m.regions || []).map((r) => (typeof r === 'string' ? r : `${r.name} (${fmt(r.tets)} tets)`)).join(', ')],
      ['node sets', Object.keys(m.node_sets || m.sets?.node_sets || {}).join(', ') || undefined],
      ['quality', q.min_dihedral_deg !== undefined ? `dihedral ${fmt(q.min_dihedral_deg)}–${fmt(q.max_dihedral_deg)}°` : undefined],
    ]),
    h('details', {}, h('summary', {}, 'all of the summary'), h('pre', {}, JSON.stringify(m, null, 2))),
  );
}

async function subjectsPage(signal) {
  const list = h('div', { id: 'mesh-list' });
  const status = h('p', { class: 'status', role: 'status' });
  const form = h(
    'form',
    { id: 'phantom-form', class: 'card' },
    h('h3', {}, 'Generate a torso phantom'),
    h('p', { class: 'muted' }, 'Two breasts on a chest wall, made to a subject\'s measurements.'),
    h('div', { class: 'grid' },
      labelled('band', 'cm', h('input', { name: 'band_cm', type: 'number', step: 'any', value: 80 })),
      labelled('cup', '', h('select', { name: 'cup' }, ['A', 'B', 'C', 'D', 'E'].map((c) => h('option', { value: c, selected: c === 'C' }, c)))),
      labelled('ptosis', '0–1', h('input', { name: 'ptosis', type: 'number', step: 'any', value: 0.3 })),
      labelled('element size', 'mm', h('input', { name: 'edge_mm', type: 'number', step: 'any', value: 20 })),
      labelled('coarse', '', h('input', { name: 'coarse', type: 'checkbox' }), 'few cells across the breast: a fast test mesh'),
      labelled('name', '', h('input', { name: 'name', type: 'text', placeholder: 'optional' })),
    ),
    h('button', { type: 'submit' }, 'Generate'),
  );
  form.addEventListener('submit', async (e) => {
    e.preventDefault();
    clearErrors(form);
    const f = new FormData(form);
    const body = {
      band_cm: fieldValue({}, f.get('band_cm')),
      cup: f.get('cup'),
      ptosis: fieldValue({}, f.get('ptosis')),
      edge_mm: fieldValue({}, f.get('edge_mm')),
    };
    if (f.get('coarse')) body.rim_cells = 4;
    if (f.get('name')) body.name = f.get('name');
    status.textContent = 'generating…';
    try {
      const m = await api('/v1/phantoms', { method: 'POST', json: body });
      status.textContent = `generated ${m.name}: ${fmt(m.nodes)} nodes, ${fmt(m.tets)} tets`;
      await refresh();
    } catch (err) {
      status.textContent = '';
      showFieldError(form, err, (p) => form.querySelector(`[name="${p.slice(1)}"]`));
    }
  });
  const upload = dropZone('Drop a volume mesh here (.msh .vtu .vtk .inp .json), or click to choose', '.msh,.vtu,.vtk,.inp,.json,.stl', async (file) => {
    const ext = extension(file.name);
    if (ext === 'stl') {
      status.textContent = `${file.name}: an STL file is a surface, not a volume; mesh it into tetrahedra first (Gmsh, TetGen) and upload the .msh`;
      return;
    }
    if (!MESH_FORMATS[ext]) {
      status.textContent = `${file.name}: unknown mesh format .${ext}`;
      return;
    }
    status.textContent = `uploading ${file.name}…`;
    try {
      const m = await api(`/v1/meshes?format=${ext}&name=${encodeURIComponent(file.name)}`, { method: 'POST', body: file, contentType: 'application/octet-stream' });
      status.textContent = `uploaded ${file.name}: ${fmt(m.nodes)} nodes, ${fmt(m.tets)} tets`;
      await refresh();
    } catch (err) {
      status.textContent = `${file.name}: ${problemText(err)}`;
    }
  });
  main.append(
    h('h2', {}, 'Subjects'),
    h('div', { class: 'two' }, form, h('div', { class: 'card' }, h('h3', {}, 'Upload a mesh'), upload, status)),
    h('h3', {}, 'Uploaded and generated meshes'),
    list,
    h('h3', {}, 'Built in'),
    table(Object.entries(BUILTINS).map(([name, what]) => ({ name, what }))),
  );
  async function refresh() {
    const { meshes } = await api('/v1/meshes');
    if (signal.aborted) return;
    list.replaceChildren(
      meshes.length
        ? h('div', { class: 'cards' }, meshes.map((m) => h('article', { class: 'card mesh', dataset: { id: m.id } }, h('h4', {}, m.name || m.id), h('p', { class: 'muted mono' }, m.id), meshSummary(m))))
        : h('p', { class: 'muted' }, 'No meshes yet: generate a phantom or upload a mesh.'),
    );
  }
  await refresh();
}

// --- traces --------------------------------------------------------------------------------

async function tracesPage(signal) {
  const list = h('div', { id: 'trace-list' });
  const status = h('p', { class: 'status', role: 'status' });
  const upload = dropZone('Drop motion capture here (.trc, .csv), or click to choose', '.trc,.csv', async (file) => {
    const ext = extension(file.name);
    if (!['trc', 'csv'].includes(ext)) {
      status.textContent = `${file.name}: a trace is .trc or .csv`;
      return;
    }
    status.textContent = `uploading ${file.name}…`;
    try {
      const t = await api(`/v1/traces?format=${ext}&name=${encodeURIComponent(file.name)}`, { method: 'POST', body: file, contentType: 'application/octet-stream' });
      status.textContent = `uploaded ${file.name}: ${t.markers?.length ?? '?'} markers, ${fmt(t.frames)} frames`;
      await refresh();
    } catch (err) {
      status.textContent = `${file.name}: ${problemText(err)}`;
    }
  });
  main.append(h('h2', {}, 'Traces'), h('div', { class: 'card' }, h('h3', {}, 'Upload a trace'), upload, status), h('h3', {}, 'Uploaded traces'), list);
  async function refresh() {
    const { traces } = await api('/v1/traces');
    if (signal.aborted) return;
    list.replaceChildren(
      traces.length
        ? h('div', { class: 'cards' }, traces.map((t) =>
            h('article', { class: 'card' },
              h('h4', {}, t.name || t.id),
              h('p', { class: 'muted mono' }, t.id),
              facts([
                ['markers', (t.markers || []).join(', ')],
                ['rate', `${fmt(t.rate_hz)} Hz`],
                ['frames', fmt(t.frames)],
                ['duration', `${fmt(t.duration_s)} s`],
                ['gaps', (t.gaps || []).length ? t.gaps.map((g) => `${g.marker} ${g.first_frame}–${g.last_frame}`).join('; ') : 'none'],
              ]))))
        : h('p', { class: 'muted' }, 'No traces yet.'),
    );
  }
  await refresh();
}

// --- forms ---------------------------------------------------------------------------------

function labelled(label, unit, input, help) {
  return h(
    'label',
    { class: 'field' },
    h('span', { class: 'label' }, label, unit && unit !== '–' ? h('span', { class: 'unit' }, ` (${unit})`) : null),
    input,
    help ? h('small', { class: 'help' }, help) : null,
    h('small', { class: 'error', role: 'alert' }),
  );
}

function clearErrors(form) {
  for (const e of form.querySelectorAll('.error')) e.textContent = '';
  for (const e of form.querySelectorAll('.invalid')) e.classList.remove('invalid');
}

/**
 * Shows a problem next to the field its pointer names (`find(pointer)`, trying the pointer
 * and then its parents), else in the form's general error slot.
 */
function showFieldError(form, err, find) {
  const p = err instanceof ApiError ? err.problem : null;
  const message = p ? p.detail || p.title : problemText(err);
  let pointer = p && typeof p.pointer === 'string' ? p.pointer : null;
  let target = null;
  while (pointer !== null && !target) {
    target = find(pointer);
    if (target || pointer === '') break;
    pointer = pointer.slice(0, pointer.lastIndexOf('/'));
  }
  const slot = target ? target.closest('.field')?.querySelector('.error') : form.querySelector('.form-error');
  if (target) target.classList.add('invalid');
  const text = p && p.pointer && !target ? `${message} (at ${p.pointer})` : message;
  if (slot) {
    slot.textContent = text;
    if (target) target.scrollIntoView({ block: 'center' });
  } else showBanner(text);
}

async function newJobPage(kind, signal) {
  if (!KINDS[kind]) kind = 'static';
  const def = KINDS[kind];
  const [{ meshes }, { traces }] = await Promise.all([api('/v1/meshes'), api('/v1/traces')]);
  if (signal.aborted) return;
  const tabs = h('nav', { class: 'tabs' }, Object.entries(KINDS).map(([k, d]) => h('a', { href: `#/new?kind=${k}`, class: k === kind ? 'active' : '' }, d.title)));
  const form = h('form', { id: 'job-form', class: 'card', novalidate: true, dataset: { kind } });
  const inputs = new Map();
  const meshOptions = (value) => [
    h('optgroup', { label: 'built in' }, Object.entries(BUILTINS).map(([n, what]) => h('option', { value: n, selected: n === value }, `${n} — ${what}`))),
    meshes.length ? h('optgroup', { label: 'uploaded' }, meshes.map((m) => h('option', { value: `id:${m.id}` }, `${m.name || m.id} (${fmt(m.tets)} tets)`))) : null,
  ];
  const input = (f) => {
    const common = { name: f.key, 'data-pointer': f.key, id: `f${f.key.replaceAll('/', '_')}` };
    switch (f.type) {
      case 'select':
        return h('select', common, f.options.map((o) => h('option', { value: o, selected: o === f.value }, o)));
      case 'mesh':
        return h('select', common, meshOptions(f.value));
      case 'trace':
        return h('select', common, h('option', { value: 'synthetic' }, 'synthetic twin (made by the model at a known α)'), traces.map((t) => h('option', { value: `id:${t.id}` }, `${t.name || t.id} (${fmt(t.frames)} frames)`)));
      case 'posture':
        return h('select', common, ['standing', 'supine', 'prone'].map((o) => h('option', { value: o, selected: o === f.value }, o)));
      case 'checkbox':
        return h('input', { ...common, type: 'checkbox', checked: f.value });
      case 'list':
        return h('input', { ...common, type: 'text', value: f.value });
      default:
        return h('input', { ...common, type: 'text', inputmode: 'decimal', value: String(f.value) });
    }
  };
  for (const g of def.groups) {
    const fields = g.fields.map((f) => {
      const el = input(f);
      inputs.set(f.key, { f, el });
      return labelled(f.label, f.unit, el, f.help);
    });
    form.append(h('fieldset', {}, h('legend', {}, g.title), h('div', { class: 'grid' }, fields)));
  }
  const values = () => {
    const v = {};
    for (const [k, { f, el }] of inputs) v[k] = f.type === 'checkbox' ? el.checked : el.value;
    return v;
  };
  const json = h('textarea', { id: 'spec-json', rows: 16, spellcheck: 'false', 'aria-label': 'the job spec as JSON' });
  let edited = false;
  json.addEventListener('input', () => {
    edited = true;
  });
  const sync = () => {
    const v = values();
    for (const { f, el } of inputs.values()) el.closest('.field').hidden = !!(f.showIf && !f.showIf(v));
    if (!edited) json.value = JSON.stringify(buildSpec(kind, v), null, 2);
  };
  form.addEventListener('input', sync);
  form.addEventListener('change', sync);
  const submit = h('button', { type: 'submit' }, 'Submit job');
  form.append(
    h('details', { class: 'json' }, h('summary', {}, 'The spec as JSON (edit it to set anything the form does not show)'), json, h('small', { class: 'error form-error', role: 'alert' })),
    h('div', { class: 'actions' }, submit),
  );
  form.addEventListener('submit', async (e) => {
    e.preventDefault();
    clearErrors(form);
    let spec;
    try {
      spec = edited ? JSON.parse(json.value) : buildSpec(kind, values());
    } catch (err) {
      form.querySelector('.form-error').textContent = `the JSON does not parse: ${err.message}`;
      form.querySelector('details.json').open = true;
      return;
    }
    submit.disabled = true;
    try {
      const row = await api('/v1/jobs', { method: 'POST', json: spec });
      location.hash = `#/jobs/${row.id}`;
    } catch (err) {
      showFieldError(form, err, (p) => (p ? form.querySelector(`[data-pointer="${CSS.escape(p)}"]`) : null));
      if (!form.querySelector('.field .error:not(:empty)')) form.querySelector('details.json').open = true;
    } finally {
      submit.disabled = false;
    }
  });
  main.append(h('h2', {}, 'New job'), tabs, h('p', { class: 'muted' }, def.blurb), form);
  sync();
}

// --- jobs ----------------------------------------------------------------------------------

function progressBar(id, percent) {
  return h('progress', { id, max: 100, value: percent ?? 0, 'aria-label': 'progress' });
}

function eta(s) {
  if (s === null || s === undefined || !Number.isFinite(s)) return '';
  if (s < 90) return `ETA ${Math.round(s)} s`;
  return `ETA ${Math.round(s / 60)} min`;
}

function statusBadge(status) {
  return h('span', { class: `badge ${status}` }, status);
}

function when(ms) {
  return ms ? new Date(ms).toLocaleString() : '–';
}

/** Follows a job's events: `update(progress)` per progress event, `done(status)` at the end. */
function follow(id, signal, update, done) {
  streamEvents(id, (name, data) => {
    if (name === 'progress') update(data);
    else if (name === 'finished') done(data.status);
  }, signal).catch(fail);
}

async function cancel(id) {
  await api(`/v1/jobs/${id}/cancel`, { method: 'POST' });
}

async function jobsPage(signal) {
  const body = h('tbody', {});
  const more = h('div', { class: 'actions' });
  main.append(
    h('div', { class: 'row' }, h('h2', {}, 'Jobs'), h('a', { class: 'button', href: '#/new' }, 'New job')),
    h('div', { class: 'table-wrap' }, h('table', { id: 'job-list' }, h('thead', {}, h('tr', {}, ['job', 'kind', 'status', 'progress', 'created', ''].map((c) => h('th', {}, c)))), body)),
    more,
  );
  const followed = new Set();
  const load = async (token) => {
    const page = await api(`/v1/jobs?page_size=25${token ? `&page_token=${token}` : ''}`);
    if (signal.aborted) return;
    if (!token) body.replaceChildren();
    for (const j of page.jobs) {
      const bar = progressBar(`progress-${j.id}`, j.status === 'succeeded' ? 100 : j.progress?.percent);
      const etaText = h('small', { class: 'muted' }, TERMINAL.includes(j.status) ? '' : eta(j.progress?.eta_s));
      const status = h('td', {}, statusBadge(j.status));
      const cancelButton = TERMINAL.includes(j.status) ? null : h('button', { class: 'small', onclick: () => cancel(j.id).then(() => load()).catch(fail) }, 'Cancel');
      body.append(
        h('tr', { dataset: { id: j.id } },
          h('td', {}, h('a', { href: `#/jobs/${j.id}`, class: 'mono' }, j.id.slice(0, 8))),
          h('td', {}, j.kind),
          status,
          h('td', { class: 'progress-cell' }, bar, etaText),
          h('td', {}, when(j.created_at_ms)),
          h('td', {}, cancelButton),
        ),
      );
      if (!TERMINAL.includes(j.status) && !followed.has(j.id) && followed.size < 8) {
        followed.add(j.id);
        follow(j.id, signal, (p) => {
          bar.value = p.percent;
          etaText.textContent = eta(p.eta_s);
          status.replaceChildren(statusBadge('running'));
        }, () => {
          followed.delete(j.id);
          load().catch(fail);
        });
      }
    }
    more.replaceChildren(page.next_page_token ? h('button', { onclick: () => load(page.next_page_token).catch(fail) }, 'More') : '');
    if (!page.jobs.length && !token) body.append(h('tr', {}, h('td', { colspan: 6, class: 'muted' }, 'No jobs yet.')));
  };
  await load();
}

async function jobPage(id, signal) {
  const row = await api(`/v1/jobs/${id}`);
  if (signal.aborted) return;
  const bar = progressBar('job-progress', row.status === 'succeeded' ? 100 : row.progress?.percent);
  const etaText = h('span', { id: 'job-eta', class: 'muted' }, TERMINAL.includes(row.status) ? '' : eta(row.progress?.eta_s));
  const status = h('span', { id: 'job-status' }, statusBadge(row.status));
  const cancelButton = h('button', { id: 'job-cancel', class: 'danger', onclick: () => cancel(id).then(() => route()).catch(fail) }, 'Cancel');
  cancelButton.hidden = TERMINAL.includes(row.status);
  const plan = row.plan || {};
  main.append(
    h('div', { class: 'row' }, h('h2', {}, `${row.kind} job`), status),
    h('p', { class: 'muted mono' }, row.id),
    h('div', { class: 'card' },
      h('div', { class: 'progress-line' }, bar, h('span', { id: 'job-percent' }, `${fmt(row.status === 'succeeded' ? 100 : row.progress?.percent ?? 0, 3)} %`), etaText, cancelButton),
      facts([
        ['submitted', when(row.created_at_ms)],
        ['started', when(row.started_at_ms)],
        ['finished', when(row.finished_at_ms)],
        ['nodes', plan.nodes !== undefined ? fmt(plan.nodes) : undefined],
        ['tets', plan.tets !== undefined ? fmt(plan.tets) : undefined],
        ['equations', plan.equations !== undefined ? fmt(plan.equations) : undefined],
        ['attempts', `${row.attempts} of ${row.max_attempts}`],
      ]),
      (plan.warnings || []).length ? h('ul', { class: 'warnings' }, plan.warnings.map((w) => h('li', {}, w))) : null,
    ),
  );
  if (row.status === 'failed' || row.status === 'cancelled') {
    main.append(h('div', { class: 'card error-card' }, h('h3', {}, row.status === 'failed' ? 'The job failed' : 'The job was cancelled'), h('pre', {}, JSON.stringify(row.error ?? 'cancelled', null, 2))));
  }
  if (!TERMINAL.includes(row.status)) {
    follow(id, signal, (p) => {
      bar.value = p.percent;
      document.getElementById('job-percent').textContent = `${fmt(p.percent, 3)} %`;
      etaText.textContent = eta(p.eta_s);
      status.replaceChildren(statusBadge('running'));
    }, () => {
      if (!signal.aborted) route();
    });
    return;
  }
  if (row.status === 'succeeded') {
    const doc = await api(`/v1/jobs/${id}/result`);
    if (signal.aborted) return;
    await resultView(id, row.kind, doc, signal);
  }
}

// --- results -------------------------------------------------------------------------------

/** Where a result's artifact is served, for downloads. */
function artifactUrl(id, name) {
  const base = `/v1/jobs/${id}`;
  const curve = name.match(/^(.*)\.csv$/);
  if (curve) return `${base}/curves/${curve[1]}?format=csv`;
  const mesh = {
    'deformed.vtu': 'format=vtu',
    'deformed.json': 'format=json',
    'deformed_surface.stl': 'format=stl',
    'lesion.vtu': 'part=lesion&format=vtu',
    'lesion.json': 'part=lesion&format=json',
    'lesion.stl': 'part=lesion&format=stl',
    'partial.vtu': 'part=partial&format=vtu',
    'partial.json': 'part=partial&format=json',
    'bra.vtu': 'part=bra&format=vtu',
    'bra.stl': 'part=bra&format=stl',
    'skin.vtu': 'part=skin&format=vtu',
    'wires.vtu': 'part=wires&format=vtu',
    'implant.vtu': 'part=implant&format=vtu',
    'implant.stl': 'part=implant&format=stl',
  }[name];
  return mesh ? `${base}/mesh?${mesh}` : null;
}

function downloads(id, doc) {
  const button = (label, name, url) =>
    h('button', {
      class: 'small',
      dataset: { download: name },
      onclick: () => api(url, { as: 'blob' }).then((b) => saveBlob(b, name)).catch(fail),
    }, label);
  const items = [button('result.json', `${id}.result.json`, `/v1/jobs/${id}/result`)];
  for (const a of doc.artifacts || []) {
    const url = artifactUrl(id, a);
    if (url) items.push(button(a, a, url));
  }
  return h('section', { class: 'card' }, h('h3', {}, 'Downloads'), h('div', { class: 'downloads' }, items));
}

async function curve(id, name) {
  return api(`/v1/jobs/${id}/curves/${name}`);
}

async function residualPlot(el, id) {
  const c = await curve(id, 'residual');
  const n = c.residual.length;
  linePlot(el, {
    title: 'Newton residual',
    x: { label: 'Newton iteration (all increments)', values: Array.from({ length: n }, (_, i) => i + 1) },
    y: 'relative residual',
    logY: true,
    series: [{ label: 'residual', values: c.residual }],
  });
}

async function view3d(el, id, doc, kind) {
  const has = (a) => (doc.artifacts || []).includes(a);
  if (!has('view.bin')) return;
  const { Viewer, decodeView } = await import('./view3d.js');
  const t0 = performance.now();
  const box = h('div', { class: 'view3d', id: 'view3d' });
  const controls = h('div', { class: 'view-controls' });
  const note = h('p', { class: 'muted', id: 'view3d-time' });
  el.append(h('section', { class: 'card' }, h('h3', {}, '3D view'), controls, box, note));
  const views = [['breast', 'format=view']];
  if (has('lesion_view.bin')) views.push(['lesion', 'part=lesion&format=view']);
  if (has('bra_view.bin')) views.push(['bra', 'part=bra&format=view']);
  if (has('implant_view.bin')) views.push(['implant', 'part=implant&format=view']);
  const decoded = await Promise.all(views.map(([, q]) => api(`/v1/jobs/${id}/mesh?${q}`, { as: 'bytes' }).then(decodeView)));
  const viewer = new Viewer(box);
  const seeThrough = kind === 'compression' || has('implant_view.bin');
  const parts = decoded.map((v, i) => {
    const name = views[i][0];
    if (i === 0) return viewer.add(name, v, { coloured: true, opacity: seeThrough ? 0.35 : 1 });
    const colour = { lesion: 0xd62728, implant: 0x6baed6 }[name] ?? 0xf0d0e8;
    return viewer.add(name, v, { coloured: false, colour, opacity: name === 'bra' ? 0.55 : 1 });
  });
  const select = h('select', { id: 'view-field', 'aria-label': 'colour by' }, viewer.fields().map((f) => h('option', { value: f.name }, f.unit ? `${f.label} (${f.unit})` : f.label)));
  select.addEventListener('change', () => viewer.colourBy(select.value));
  const preferred = { bra_fit: 'contact_pressure_kpa' }[kind];
  if (preferred && viewer.fields().some((f) => f.name === preferred)) {
    select.value = preferred;
    viewer.colourBy(preferred);
  }
  const ghost = h('input', { type: 'checkbox', id: 'view-undeformed' });
  ghost.addEventListener('change', () => viewer.overlay(ghost.checked));
  const clear = h('input', { type: 'checkbox', id: 'view-see-through', checked: seeThrough });
  clear.addEventListener('change', () => {
    const m = parts[0].mesh.material;
    m.opacity = clear.checked ? 0.35 : 1;
    m.transparent = clear.checked;
    m.depthWrite = !clear.checked;
    m.needsUpdate = true;
    viewer.render();
  });
  const toggles = parts.slice(1).map((part) => {
    const box = h('input', { type: 'checkbox', id: `view-part-${part.name}`, checked: true });
    box.addEventListener('change', () => {
      part.mesh.visible = box.checked;
      viewer.render();
    });
    return h('label', {}, box, ` ${part.name}`);
  });
  controls.append(
    h('label', {}, 'colour by ', select),
    h('label', {}, ghost, ' undeformed overlay'),
    h('label', {}, clear, ' see-through skin'),
    ...toggles,
  );
  const triangles = decoded.reduce((s, v) => s + v.triangles, 0);
  const ms = performance.now() - t0;
  note.textContent = `${fmt(triangles)} triangles, opened in ${Math.round(ms)} ms`;
  note.dataset.ms = String(ms);
  window.mammasimViewer = viewer;
}

async function resultView(id, kind, doc, signal) {
  const out = h('div', { id: 'result' });
  main.append(out);
  const summary = h('section', { class: 'card' }, h('h3', {}, 'Result'));
  out.append(summary);
  const grid = h('div', { class: 'plots-grid' });
  const plots = h('section', { class: 'card plots' }, h('h3', {}, 'Curves'), grid);
  const tasks = [];
  if (kind === 'static' || kind === 'compression' || kind === 'bra_fit' || kind === 'implant') {
    const s = kind === 'compression' || kind === 'implant' ? doc.solve : doc;
    summary.append(facts([
      ['element', s?.element],
      ['largest displacement', s?.max_displacement_mm !== undefined ? `${fmt(s.max_displacement_mm)} mm` : undefined],
      ['largest von Mises stress', s?.max_von_mises_kpa !== undefined ? `${fmt(s.max_von_mises_kpa)} kPa` : undefined],
      ['Newton iterations', s?.newton_iterations],
      ['increments', s?.increments],
      ['smallest J', s?.min_jacobian !== undefined ? fmt(s.min_jacobian) : undefined],
      ['wall time', s?.wall_s !== undefined ? `${fmt(s.wall_s)} s` : undefined],
    ]));
    if (s?.landmarks && Object.keys(s.landmarks).length) summary.append(h('h4', {}, 'Landmarks'), tableByName(s.landmarks, 'landmark'));
    if (kind === 'compression') {
      summary.append(h('h4', {}, 'Lesion'), tableByName({ lesion: doc.lesion }, 'part'));
      if (s?.plates?.length) summary.append(h('h4', {}, 'Plates'), table(s.plates));
    }
    if (kind === 'implant') {
      summary.append(
        h('h4', {}, 'Pockets'),
        table(
          (doc.pockets || []).map((p) => ({
            pocket: p.name,
            'pressure (kPa)': p.pressure_kpa,
            'volume (mL)': p.volume_ml,
            'target (mL)': p.target_ml,
            'volume error': p.volume_error,
            'nodes split': p.split_nodes,
          })),
        ),
      );
      if (doc.implants?.length) {
        summary.append(
          h('h4', {}, 'Implants (set in and settled)'),
          table(
            doc.implants.map((i) => ({
              implant: i.name,
              'volume (mL)': i.volume_ml,
              'as placed (mL)': i.placed_volume_ml,
              'mean pressure (kPa)': i.mean_pressure_kpa,
              'wall settled, max (mm)': i.settle_max_mm,
              'wall settled, RMS (mm)': i.settle_rms_mm,
              tets: i.tets,
            })),
          ),
        );
      }
    }
    if (kind === 'bra_fit') {
      const mp = doc.max_pressure;
      summary.append(facts([
        ['peak contact pressure', mp ? `${fmt(mp.pressure_kpa)} kPa under the ${mp.component}` : undefined],
        ['skin nodes in contact', doc.nodes_in_contact],
        ['deepest penetration', doc.max_penetration_mm !== undefined ? `${fmt(doc.max_penetration_mm)} mm` : undefined],
        ['cup gap', doc.cup_gap_mm ? Object.entries(doc.cup_gap_mm).map(([k, v]) => `${k} ${fmt(v)} mm`).join(', ') : undefined],
        ['wall time', doc.seconds !== undefined ? `${fmt(doc.seconds)} s` : undefined],
      ]));
      if (doc.components) summary.append(h('h4', {}, 'Bra components'), tableByName(doc.components, 'component'));
      if (doc.wires && Object.keys(doc.wires).length) summary.append(h('h4', {}, 'Wires'), tableByName(doc.wires, 'wire'));
      if (doc.bust) summary.append(h('h4', {}, 'Bust points'), facts(Object.entries(doc.bust).map(([k, v]) => [k.replaceAll('_', ' '), Array.isArray(v) ? v.map((x) => fmt(x)).join(', ') : fmt(v)])));
    }
    out.append(plots);
    if ((doc.curves || []).includes('residual')) tasks.push(residualPlot(grid, id));
    if ((doc.curves || []).includes('walking')) tasks.push(genericCurve(grid, id, 'walking'));
    if ((doc.curves || []).includes('plate_force')) {
      tasks.push(perPartPlots(grid, id, 'plate_force', { x: '_travel_mm', y: '_force_n', title: (p) => `${p} plate: force against travel`, xLabel: 'plate travel (mm)', yLabel: 'force on the breast (N)', series: 'force' }));
    }
    if ((doc.curves || []).includes('pocket_pressure')) {
      tasks.push(perPartPlots(grid, id, 'pocket_pressure', { x: '_volume_ml', y: '_pressure_kpa', title: (p) => `${p} pocket: pressure against volume`, xLabel: 'pocket volume (mL)', yLabel: 'pressure (kPa)', series: 'pressure' }));
    }
    tasks.push(view3d(out, id, doc, kind));
  } else if (kind === 'calibrate') {
    const u = doc.uncertainty;
    summary.append(facts([
      ['best α', fmt(doc.best_alpha)],
      ['interval', u ? `${fmt(u.interval[0])} – ${fmt(u.interval[1])} (${Math.round(100 * u.confidence)} %)` : undefined],
      ['std', u ? fmt(u.std) : undefined],
      ['objective', doc.objective],
      ['identifiable', doc.identifiable === undefined || doc.identifiable === null ? undefined : String(doc.identifiable)],
    ]));
    if (doc.gssm_steps?.length) summary.append(h('h4', {}, 'Golden-section steps'), table(doc.gssm_steps));
    if (doc.best_materials?.length) summary.append(h('h4', {}, 'Calibrated materials'), table(doc.best_materials));
    out.append(plots);
    tasks.push(calibrationPlots(grid, id, doc));
  } else if (kind === 'dynamic') {
    out.append(plots);
    for (const c of doc.curves || []) tasks.push(genericCurve(grid, id, c));
  }
  summary.append(h('details', {}, h('summary', {}, 'the whole report'), h('pre', { class: 'report' }, JSON.stringify(doc, null, 2))));
  out.append(downloads(id, doc));
  const results = await Promise.allSettled(tasks);
  if (signal.aborted) return;
  for (const r of results) if (r.status === 'rejected') fail(r.reason);
}

const UNITS = { mm: 'mm', pct: '%', deg: '°', s: 's', kpa: 'kPa', n: 'N' };
function unitOf(column) {
  const u = column.split('_').pop();
  return UNITS[u] || '';
}
function labelOf(column) {
  const parts = column.split('_');
  if (UNITS[parts[parts.length - 1]]) parts.pop();
  const u = unitOf(column);
  return `${parts.join(' ')}${u ? ` (${u})` : ''}`;
}

async function genericCurve(el, id, name) {
  const c = await curve(id, name);
  const cols = Object.keys(c);
  const xName = cols.includes('t_s') ? 't_s' : cols[0];
  const ys = cols.filter((k) => k !== xName && !/^(step|iteration)$/.test(k));
  const byUnit = new Map();
  for (const k of ys) byUnit.set(unitOf(k), [...(byUnit.get(unitOf(k)) || []), k]);
  for (const [unit, ks] of byUnit) {
    linePlot(el, {
      title: ks.length === 1 ? `${labelOf(ks[0])} against ${labelOf(xName)}` : `${name.replaceAll('_', ' ')} (${UNITS[unit] || unit || 'no unit'})`,
      x: { label: labelOf(xName), values: c[xName] },
      y: ks.length === 1 ? labelOf(ks[0]) : unit,
      series: ks.map((k) => ({ label: labelOf(k), values: c[k] })),
    });
  }
}

/**
 * One plot per part of a curve whose columns come in pairs, `{part}{x}` and `{part}{y}`
 * (each plate's force against travel, each pocket's pressure against volume).
 */
async function perPartPlots(el, id, name, { x, y, title, xLabel, yLabel, series }) {
  const c = await curve(id, name);
  const parts = Object.keys(c).filter((k) => k.endsWith(x)).map((k) => k.slice(0, -x.length));
  for (const p of parts) {
    linePlot(el, {
      title: title(p.replaceAll('_', ' ')),
      x: { label: xLabel, values: c[`${p}${x}`] },
      y: yLabel,
      series: [{ label: `${p} ${series}`, values: c[`${p}${y}`], points: true }],
    });
  }
}

async function calibrationPlots(el, id, doc) {
  const names = doc.curves || [];
  const interval = doc.uncertainty?.interval;
  if (names.includes('rmse')) {
    const c = await curve(id, 'rmse');
    linePlot(el, {
      title: 'Eq. 19 RMSE against α',
      x: { label: 'α', values: c.alpha },
      y: 'RMSE (%)',
      series: [
        { label: 'Eq. 19 RMSE', values: c.rmse_eq19_pct },
        { label: 'noise floor', values: c.eq19_noise_floor_pct, dash: [6, 4], colour: '#888' },
      ],
      xBand: interval,
      xBandLabel: interval ? `shaded: the ${Math.round(100 * doc.uncertainty.confidence)} % confidence interval of α, ${fmt(interval[0])} to ${fmt(interval[1])}` : undefined,
    });
    if (c.trajectory_rms_mm?.some((v) => v !== null)) {
      linePlot(el, {
        title: 'Nipple trajectory misfit against α',
        x: { label: 'α', values: c.alpha },
        y: 'RMS (mm)',
        series: [
          { label: 'trajectory RMS', values: c.trajectory_rms_mm },
          { label: 'noise floor', values: c.trajectory_noise_floor_mm, dash: [6, 4], colour: '#888' },
        ],
        xBand: interval,
      });
    }
  }
  if (names.includes('dl_curves')) {
    const c = await curve(id, 'dl_curves');
    const fem = Object.keys(c).filter((k) => k.startsWith('dl_fem_alpha_'));
    const alphaOf = (k) => Number(k.slice('dl_fem_alpha_'.length, -'_pct'.length));
    const best = fem.sort((a, b) => Math.abs(alphaOf(a) - doc.best_alpha) - Math.abs(alphaOf(b) - doc.best_alpha))[0];
    linePlot(el, {
      title: 'Nipple distance change against lean angle',
      x: { label: 'lean angle θ (°)', values: c.theta_deg },
      y: 'dL (%)',
      series: [
        { label: 'measured', values: c.dl_exp_pct, points: true },
        ...(best ? [{ label: `simulated, α = ${fmt(alphaOf(best))}`, values: c[best] }] : []),
      ],
    });
  }
  if (names.includes('trajectories')) {
    const c = await curve(id, 'trajectories');
    for (const side of ['left', 'right']) {
      linePlot(el, {
        title: `${side} nipple in the body frame`,
        x: { label: 'time (s)', values: c.t_s },
        y: 'position (mm)',
        series: ['y', 'z'].flatMap((a, i) => [
          { label: `measured ${a}`, values: c[`exp_${side}_${a}_mm`], colour: ['#1f77b4', '#2ca02c'][i], points: false },
          { label: `simulated ${a}`, values: c[`fem_${side}_${a}_mm`], colour: ['#d62728', '#ff7f0e'][i], dash: [6, 3], points: false },
        ]),
      });
    }
  }
}

route();
