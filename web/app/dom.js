// A small DOM builder: h('div', {class: 'card', onclick: fn}, 'text', child, ...).

export function h(tag, attrs = {}, ...children) {
  const el = document.createElement(tag);
  for (const [k, v] of Object.entries(attrs || {})) {
    if (v === undefined || v === null || v === false) continue;
    if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
    else if (k === 'class') el.className = v;
    else if (k === 'dataset') Object.assign(el.dataset, v);
    else if (k === 'value') el.value = v;
    else if (k === 'checked') el.checked = !!v;
    else el.setAttribute(k, v === true ? '' : v);
  }
  for (const c of children.flat(Infinity)) {
    if (c === undefined || c === null || c === false) continue;
    el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
  return el;
}

/** A number for people: `digits` significant decimals, no exponent for everyday sizes. */
export function fmt(x, digits = 3) {
  if (x === null || x === undefined) return '–';
  if (typeof x !== 'number') return String(x);
  if (!Number.isFinite(x)) return String(x);
  if (Number.isInteger(x) && Math.abs(x) < 1e9) return String(x);
  const a = Math.abs(x);
  if (a !== 0 && (a < 1e-3 || a >= 1e6)) return x.toExponential(2);
  return x.toFixed(Math.max(0, digits - Math.max(0, Math.floor(Math.log10(a || 1)))));
}

/** A table of an array of rows (objects): a column per key, numbers formatted. */
export function table(rows, columns) {
  if (!rows || !rows.length) return h('p', { class: 'muted' }, 'none');
  const cols = columns || [...new Set(rows.flatMap((r) => Object.keys(r)))];
  const cell = (v) => {
    if (Array.isArray(v)) return v.map((x) => fmt(x)).join(', ');
    if (v && typeof v === 'object') return JSON.stringify(v);
    return fmt(v);
  };
  return h(
    'div',
    { class: 'table-wrap' },
    h(
      'table',
      {},
      h('thead', {}, h('tr', {}, cols.map((c) => h('th', {}, c.replaceAll('_', ' '))))),
      h('tbody', {}, rows.map((r) => h('tr', {}, cols.map((c) => h('td', {}, cell(r[c])))))),
    ),
  );
}

/** A table of an object of objects (landmarks by name): the name as the first column. */
export function tableByName(obj, nameColumn = 'name') {
  return table(Object.entries(obj || {}).map(([k, v]) => ({ [nameColumn]: k, ...(typeof v === 'object' ? v : { value: v }) })));
}

/** A list of label: value pairs. */
export function facts(pairs) {
  return h(
    'dl',
    { class: 'facts' },
    pairs.filter(([, v]) => v !== undefined).map(([k, v]) => [h('dt', {}, k), h('dd', {}, v)]),
  );
}
