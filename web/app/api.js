// The app's only way to the service: the public /v1 API, with the API key (if any) kept in
// this browser session. Errors are the API's problem documents, thrown as ApiError.

const KEY = 'mammasim.api_key';

export function apiKey() {
  return sessionStorage.getItem(KEY) || '';
}

export function setApiKey(key) {
  if (key) sessionStorage.setItem(KEY, key);
  else sessionStorage.removeItem(KEY);
}

/** A non-2xx answer: `status` and the problem document (`title`, `detail`, `pointer`). */
export class ApiError extends Error {
  constructor(status, problem) {
    super(problem.detail || problem.title || `HTTP ${status}`);
    this.status = status;
    this.problem = problem;
  }
}

const listeners = new Set();
/** `fn(error)` is called for every 401, so the page can ask for a key. */
export function onUnauthorized(fn) {
  listeners.add(fn);
}

function headers(extra = {}) {
  const h = { ...extra };
  const key = apiKey();
  if (key) h.Authorization = `Bearer ${key}`;
  return h;
}

async function problemOf(resp) {
  const text = await resp.text();
  try {
    return JSON.parse(text);
  } catch {
    return { title: resp.statusText, detail: text.slice(0, 300) || `HTTP ${resp.status}` };
  }
}

/**
 * `fetch` against the API. `json` is sent as a JSON body, `body` as is (a file); the answer
 * is parsed as `as` says: 'json' (default), 'text', 'bytes' (ArrayBuffer), 'blob'.
 */
export async function api(path, { method = 'GET', json, body, contentType, as = 'json' } = {}) {
  const extra = {};
  if (json !== undefined) {
    extra['Content-Type'] = 'application/json';
    body = JSON.stringify(json);
  } else if (contentType) {
    extra['Content-Type'] = contentType;
  }
  const resp = await fetch(path, { method, headers: headers(extra), body });
  if (!resp.ok) {
    const err = new ApiError(resp.status, await problemOf(resp));
    if (resp.status === 401) listeners.forEach((fn) => fn(err));
    throw err;
  }
  if (as === 'text') return resp.text();
  if (as === 'bytes') return resp.arrayBuffer();
  if (as === 'blob') return resp.blob();
  return resp.json();
}

/**
 * A job's server-sent events, read with `fetch` (EventSource cannot send the API key):
 * `onEvent(name, data)` per event until the stream ends or `signal` aborts.
 */
export async function streamEvents(jobId, onEvent, signal) {
  const resp = await fetch(`/v1/jobs/${encodeURIComponent(jobId)}/events`, {
    headers: headers({ Accept: 'text/event-stream' }),
    signal,
  });
  if (!resp.ok) {
    const err = new ApiError(resp.status, await problemOf(resp));
    if (resp.status === 401) listeners.forEach((fn) => fn(err));
    throw err;
  }
  const reader = resp.body.getReader();
  const decoder = new TextDecoder();
  let buffer = '';
  for (;;) {
    const { value, done } = await reader.read();
    if (done) break;
    buffer += decoder.decode(value, { stream: true });
    let end;
    while ((end = buffer.indexOf('\n\n')) >= 0) {
      const block = buffer.slice(0, end);
      buffer = buffer.slice(end + 2);
      let name = 'message';
      const data = [];
      for (const line of block.split('\n')) {
        if (line.startsWith('event:')) name = line.slice(6).trim();
        else if (line.startsWith('data:')) data.push(line.slice(5).trimStart());
      }
      if (data.length) {
        let parsed = data.join('\n');
        try {
          parsed = JSON.parse(parsed);
        } catch {
          /* a keep-alive or a plain message */
        }
        onEvent(name, parsed);
      }
    }
  }
}

/** Saves `blob` as a file named `name` (a download the browser shows). */
export function saveBlob(blob, name) {
  const url = URL.createObjectURL(blob);
  const a = document.createElement('a');
  a.href = url;
  a.download = name;
  document.body.append(a);
  a.click();
  a.remove();
  setTimeout(() => URL.revokeObjectURL(url), 10000);
}
