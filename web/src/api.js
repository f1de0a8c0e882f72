// The daemon's HTTP/JSON API (server/API.md). Every call the page makes goes through here;
// the polling views only ever GET.

export class ApiError extends Error {
  constructor(status, body, fallback) {
    const e = body && typeof body === 'object' && body.error ? body.error : null;
    super(e?.message || fallback || `HTTP ${status}`);
    this.status = status;
    this.code = e?.code || '';
    this.fields = Array.isArray(e?.fields) ? e.fields : [];
  }
}

const API = '/api';

async function request(method, path, body) {
  const init = { method, headers: { Accept: 'application/json' }, cache: 'no-store' };
  if (body !== undefined) {
    init.headers['Content-Type'] = 'application/json';
    init.body = typeof body === 'string' ? body : JSON.stringify(body);
  }
  let res;
  try {
    res = await fetch(API + path, init);
  } catch (err) {
    throw new ApiError(0, null, `cannot reach the daemon (${err.message})`);
  }
  const text = await res.text();
  let data = null;
  if (text) {
    try {
      data = JSON.parse(text);
    } catch {
      if (res.ok) throw new ApiError(res.status, null, `the daemon answered ${path} with something that is not JSON`);
    }
  }
  if (!res.ok) throw new ApiError(res.status, data, `${method} ${path}: HTTP ${res.status} ${res.statusText}`);
  return data;
}

export const api = {
  // A page of studies, newest first: at most limit below the study id `before` (null: the
  // newest), and `next`, the before= of the following page (null on the last).
  studies: (limit, before = null) =>
    request('GET', `/studies?limit=${encodeURIComponent(limit)}&${before === null ? 'order=desc' : `before=${encodeURIComponent(before)}`}`),
  study: (id) => request('GET', `/studies/${encodeURIComponent(id)}`),
  fit: (id) => request('GET', `/studies/${encodeURIComponent(id)}/fit`),
  points: (id) => request('GET', `/studies/${encodeURIComponent(id)}/points`),
  point: (id, pid) => request('GET', `/studies/${encodeURIComponent(id)}/points/${encodeURIComponent(pid)}`),
  pointRuns: (id, pid) => request('GET', `/studies/${encodeURIComponent(id)}/points/${encodeURIComponent(pid)}/runs`),
  run: (rid, series = false) => request('GET', `/runs/${encodeURIComponent(rid)}${series ? '?series=1' : ''}`),
  submit: (specText) => request('POST', '/studies', specText),
  cancel: (id) => request('DELETE', `/studies/${encodeURIComponent(id)}`),
  retry: (id) => request('POST', `/studies/${encodeURIComponent(id)}/retry`),
};

// Workers of the daemon's executor, from /metrics (for a wall-clock estimate); 0: unknown.
export async function workers() {
  try {
    const res = await fetch('/metrics', { cache: 'no-store' });
    if (!res.ok) return 0;
    const m = /^wetsweep_workers\s+(\d+(?:\.\d+)?)\s*$/m.exec(await res.text());
    return m ? Number(m[1]) : 0;
  } catch {
    return 0;
  }
}

// The ready specs the build copied from the repository's studies/ (beside index.html).
const BASE = import.meta.env.BASE_URL;

export async function readySpecs() {
  const res = await fetch(`${BASE}studies/index.json`, { cache: 'no-store' });
  if (!res.ok) return [];
  const list = await res.json();
  return Array.isArray(list) ? list : [];
}

export async function readySpecText(file) {
  const res = await fetch(`${BASE}studies/${encodeURIComponent(file)}`, { cache: 'no-store' });
  if (!res.ok) throw new Error(`cannot load studies/${file}: HTTP ${res.status}`);
  return res.text();
}
