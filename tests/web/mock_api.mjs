// A stand-in for `wetsweep serve` for fast work on the web page: serves the built page as the
// daemon does (/, /{path} and /web/{path} from WEB_DIR) and canned JSON for the API routes of
// server/API.md, from one synthetic study. Never used by the e2e test, which runs the daemon.
//   node tests/web/mock_api.mjs [--port 8089] [--web web/dist]
import http from 'node:http';
import fs from 'node:fs';
import path from 'node:path';

const args = process.argv.slice(2);
const opt = (name, def) => {
  const i = args.indexOf(name);
  return i >= 0 ? args[i + 1] : def;
};
const PORT = Number(opt('--port', '8089'));
const WEB = path.resolve(opt('--web', path.join(path.dirname(new URL(import.meta.url).pathname), '../../web/dist')));

// ---- a synthetic study: master model F_ex L = (1 + chi h / s_cb) a E_cb + b h ----
const A = 6.0, CHI = 0.004, B = 0.55;
let seed = 12345;
const rand = () => ((seed = (seed * 1103515245 + 12345) % 2147483648) / 2147483648);
const model = (p) => ((1 + (CHI * p.h) / p.s_cb) * A * p.E_cb + B * p.h) / p.L;
const iso = (t) => new Date(t * 1000).toISOString().replace(/\.\d+Z$/, 'Z');
const T0 = Date.now() / 1000 - 3600;

const grid = [];
for (const h of [3, 4, 5, 6]) grid.push({ L: 10, h, E_cb: 0.375, s_cb: 0.0625 });
for (const E_cb of [0.25, 0.5]) grid.push({ L: 10, h: 5, E_cb, s_cb: 0.0625 });
for (const L of [14, 20]) grid.push({ L, h: 5, E_cb: 0.375, s_cb: 0.0625 });
grid.push({ L: 10, h: 7, E_cb: 0.375, s_cb: 0.0625 }); // still running, unbracketed

let runId = 500;
const runs = new Map();
const points = grid.map((g, idx) => {
  const truth = model(g) * (1 + 0.03 * (rand() - 0.5));
  const running = idx === grid.length - 1;
  const w = truth * 0.04;
  const N = Math.round((0.64 * g.L * 2 * g.L * g.h) / (Math.PI / 6));
  const pr = [];
  const Fs = running ? [truth * 0.7, truth * 0.85] : [truth * 0.6, truth * 1.4, truth * 0.9, truth * 1.1, truth * 0.97, truth * 1.03];
  Fs.forEach((F, k) => {
    const id = ++runId;
    const outcome = running && k === 1 ? null : F > truth ? 'flowing' : 'arrested';
    const t_end = outcome === 'arrested' ? 40 + 30 * rand() : outcome ? 100 : null;
    const t = [], Ey = [], Ex = [], Ez = [];
    const n = Math.round((t_end ?? 35) / 0.5);
    for (let i = 0; i <= n; i++) {
      const tt = i * 0.5;
      const hot = 40 * 0.375 * N * 0.5 * Math.exp(-tt / 2);
      const flow = outcome === 'flowing' || (!outcome && k === 1) ? 0.8 * N * (F - truth * 0.8) ** 2 * 3 + 0.05 * N : 0;
      const rest = outcome === 'arrested' ? 0.05 * N * Math.exp(-tt / 6) + 1e-3 * N : 0;
      const e = hot + flow + rest;
      const noise = 1 + 0.15 * (rand() - 0.5);
      t.push(tt); Ey.push(e * noise); Ex.push(e * 0.3 * noise); Ez.push(e * 0.2 * noise);
    }
    runs.set(id, {
      id, round: Math.floor(k / 2), F, seed: String(1000 + id), status: outcome ? 'done' : 'running', outcome,
      stop_reason: outcome ? 'decided' : '', verdict: outcome === 'flowing' ? 'hot: ruptures per collision above 0.01' : outcome ? 'cold for 400 collisions per particle' : '',
      t_decided: outcome ? t_end - 0.5 : null, t_end, events: 1000000 + id, cpu_s: 2 + 3 * rand(), wall_s: 3, attempts: 1,
      host: 'mock', engine_version: '0.1.0', created_at: iso(T0), created_at_unix: T0,
      started_at: iso(T0), started_at_unix: T0, finished_at: outcome ? iso(T0 + 60) : null, finished_at_unix: outcome ? T0 + 60 : null,
      links: { self: `/api/runs/${id}`, series: `/api/runs/${id}?series=1` },
      series: { t, E_x: Ex, E_y: Ey, E_z: Ez },
    });
    pr.push(id);
  });
  return {
    id: 31 + idx, idx, ...g, N, seed: String(900 + idx), status: running ? 'running' : 'complete', round: running ? 1 : 3,
    bracketed: !running, F_ex: running ? null : truth, interval: running ? [truth * 0.85, null] : [truth - w, truth + w],
    F_ex_L: running ? null : truth * g.L, w: running ? null : 2 * w, w_rel: running ? null : (2 * w) / truth,
    runs: pr.length, undecided: 0, cpu_s: 20 * rand(), stop_reason: running ? '' : 'tolerance', message: '',
    updated_at: iso(T0 + 100), updated_at_unix: T0 + 100, run_ids: pr,
    links: { self: `/api/studies/7/points/${31 + idx}`, runs: `/api/studies/7/points/${31 + idx}/runs` },
  };
});

const study = {
  id: 7, name: 'mock h, E_cb and L sections', status: 'running', priority: 1, description: 'a synthetic study of the mock API',
  message: '', spec: { name: 'mock' },
  progress: { points_total: points.length, points_done: points.length - 1, points_failed: 0, points_running: 1,
    runs_done: [...runs.values()].filter((r) => r.status === 'done').length, runs_running: 1, runs_queued: 0, runs_failed: 0,
    cpu_s: 812.4, remaining_s: 95.0, fraction: (points.length - 1) / points.length },
  created_at: iso(T0), created_at_unix: T0, updated_at: iso(T0 + 100), updated_at_unix: T0 + 100, finished_at: null, finished_at_unix: null,
  links: { self: '/api/studies/7' },
};
const studies = [
  study,
  { ...study, id: 8, name: 'smoke', status: 'complete', progress: { ...study.progress, points_total: 1, points_done: 1, points_running: 0, runs_done: 6, runs_running: 0, remaining_s: null, cpu_s: 31 }, finished_at: iso(T0 + 50), finished_at_unix: T0 + 50 },
  { ...study, id: 9, name: 'queued big sweep', status: 'queued', progress: { ...study.progress, points_total: 60, points_done: 0, points_running: 0, runs_done: 0, runs_running: 0, runs_queued: 4, remaining_s: null, cpu_s: 0 } },
];

// ---- the fit report, in the shape of orchestrator/fits.hpp ----
function lsq(X, y, s) { // weighted least squares by normal equations (fine for a mock)
  const n = X[0].length, M = Array.from({ length: n }, () => Array(n).fill(0)), v = Array(n).fill(0);
  X.forEach((row, i) => { const w = 1 / s[i] ** 2; for (let a = 0; a < n; a++) { v[a] += w * row[a] * y[i]; for (let b = 0; b < n; b++) M[a][b] += w * row[a] * row[b]; } });
  const inv = invert(M); const c = inv.map((r) => r.reduce((acc, x, j) => acc + x * v[j], 0));
  const chi2 = X.reduce((acc, row, i) => acc + ((y[i] - row.reduce((q, x, j) => q + x * c[j], 0)) / s[i]) ** 2, 0);
  const dof = y.length - n; const scale = dof > 0 ? Math.sqrt(chi2 / dof) : NaN;
  return { c, err: inv.map((r, i) => Math.sqrt(r[i]) * scale), chi2, dof };
}
function invert(M) {
  const n = M.length, A2 = M.map((r, i) => [...r, ...Array.from({ length: n }, (_, j) => (i === j ? 1 : 0))]);
  for (let i = 0; i < n; i++) { let p = i; for (let k = i + 1; k < n; k++) if (Math.abs(A2[k][i]) > Math.abs(A2[p][i])) p = k; [A2[i], A2[p]] = [A2[p], A2[i]];
    const d = A2[i][i]; for (let j = 0; j < 2 * n; j++) A2[i][j] /= d;
    for (let k = 0; k < n; k++) if (k !== i) { const f = A2[k][i]; for (let j = 0; j < 2 * n; j++) A2[k][j] -= f * A2[i][j]; } }
  return A2.map((r) => r.slice(n));
}
const fc = (name, value, e) => ({ name, value, stderr: e, stderr_plain: e, lo95: value - 2.1 * e, hi95: value + 2.1 * e, identified: true, has_error: true });
function fitReport() {
  const used = points.filter((p) => p.bracketed);
  const y = used.map((p) => p.F_ex * p.L), s = used.map((p) => ((p.interval[1] - p.interval[0]) / 3.92) * p.L);
  const m = lsq(used.map((p) => [p.E_cb, (p.E_cb * p.h) / p.s_cb, p.h]), y, s);
  const nv = lsq(used.map((p) => [p.E_cb, p.h]), y, s);
  const sec = (varied, members, fixed) => {
    const r = lsq(members.map((p) => [1, p[varied]]), members.map((p) => p.F_ex * p.L), members.map((p) => ((p.interval[1] - p.interval[0]) / 3.92) * p.L));
    return { model: `section:${varied}`, formula: `F_ex L = intercept + slope ${varied}`, ok: true, solved: true, message: '', n_used: members.length,
      used_ids: members.map((p) => p.id), excluded: [], constants: [fc('intercept', r.c[0], r.err[0]), fc('slope', r.c[1], r.err[1])],
      rank: 2, dof: r.dof, chi2: r.chi2, chi2_red: r.chi2 / r.dof, p_fit: 0.4, residuals: members.map((p) => ({ id: p.id, x: p[varied], y: p.F_ex * p.L })),
      varied, fixed, line: { x: [Math.min(...members.map((p) => p[varied])), Math.max(...members.map((p) => p[varied]))],
        y: [Math.min(...members.map((p) => p[varied])), Math.max(...members.map((p) => p[varied]))].map((x) => r.c[0] + r.c[1] * x) },
      ...(varied === 'L' ? { mean: fc('mean', 5.93, 0.05), slope_zero: { tested: true, consistent: true, p: 0.4, verdict: 'slope consistent with zero (p = 0.4): F_ex L does not depend on L' } } : {}) };
  };
  const chi = m.c[1] / m.c[0];
  return {
    studies: [7], points: points.length, points_bracketed: used.length,
      points_given: used.length, points_used: used.length, excluded: ['point 39: hi = inf (unbracketed: only a lower bound)'],
      models: [
        { model: 'naive', formula: 'F_ex L = a E_cb + b h', ok: true, solved: true, message: '', n_used: used.length, constants: [fc('a', nv.c[0], nv.err[0]), fc('b', nv.c[1], nv.err[1])], dof: nv.dof, chi2: nv.chi2, chi2_red: nv.chi2 / nv.dof, p_fit: 0.01 },
        { model: 'master', formula: 'F_ex L = (1 + chi h / s_cb) a~ E_cb + b~ h', ok: true, solved: true, message: '', n_used: used.length,
          constants: [fc('a~', m.c[0], m.err[0]), fc('chi', chi, 0.2 * Math.abs(chi)), fc('b~', m.c[2], m.err[2]), fc('a~chi', m.c[1], m.err[1])], dof: m.dof, chi2: m.chi2, chi2_red: m.chi2 / m.dof, p_fit: 0.5 },
      ],
      sections: [
        sec('h', used.filter((p) => p.L === 10 && p.E_cb === 0.375), { L: 10, E_cb: 0.375, s_cb: 0.0625 }),
        sec('E_cb', used.filter((p) => p.L === 10 && p.h === 5), { L: 10, h: 5, s_cb: 0.0625 }),
        sec('L', used.filter((p) => p.h === 5 && p.E_cb === 0.375), { h: 5, E_cb: 0.375, s_cb: 0.0625 }),
      ],
      consistency: { compared: true, naive_rejected: true, verdict: 'the naive model is rejected (F-test p = 0.003): the h and E_cb sections need the master model\'s chi; the master model fits every point (chi2/dof = 0.9)' },
      interpretation: { available: true, message: '', C_f: 0.5, nu: fc('nu', (m.c[0] * 0.5) / 4, 0.1), C_U_dh: fc('C_U dh', (m.c[2] * 0.5) / 2, 0.02),
        measured: { n: 0, C_f: { name: 'C_f', value: null, identified: false }, nu: { name: 'nu', value: null, identified: false }, C_U_dh: { name: 'C_U dh', value: null, identified: false } } },
      collapse: used.map((p) => { const pred = [p.E_cb, (p.E_cb * p.h) / p.s_cb, p.h].reduce((a, x, j) => a + x * m.c[j], 0);
        return { id: p.id, L: p.L, h: p.h, E_cb: p.E_cb, s_cb: p.s_cb, y: p.F_ex * p.L, y_lo: p.interval[0] * p.L, y_hi: p.interval[1] * p.L, prediction: pred, prediction_error: 0.1 }; }),
  };
}

// ---- HTTP ----
const send = (res, status, body, type = 'application/json') => {
  res.writeHead(status, { 'Content-Type': type, 'Cache-Control': 'no-cache' });
  res.end(Buffer.isBuffer(body) || typeof body === 'string' ? body : JSON.stringify(body));
};
const err = (res, status, code, message, extra = {}) => send(res, status, { error: { code, message, ...extra } });
const MIME = { '.html': 'text/html; charset=utf-8', '.js': 'text/javascript', '.css': 'text/css', '.json': 'application/json', '.svg': 'image/svg+xml', '.png': 'image/png' };

function serveStatic(res, rel) {
  if (rel.split('/').some((s) => s === '..' || s.startsWith('.'))) return err(res, 404, 'not_found', 'no such file');
  const file = path.join(WEB, rel || 'index.html');
  fs.readFile(file, (e, data) => (e ? err(res, 404, 'not_found', `no file ${rel}`) : send(res, 200, data, MIME[path.extname(file)] || 'application/octet-stream')));
}

function validate(spec) {
  const fields = [];
  if (typeof spec !== 'object' || spec === null || Array.isArray(spec)) return [{ field: '', reason: 'must be a JSON object' }];
  if (typeof spec.name !== 'string' || !spec.name) fields.push({ field: 'name', reason: 'must be a non-empty string' });
  if ('priority' in spec && !(Number.isInteger(spec.priority) && spec.priority >= 1)) fields.push({ field: 'priority', reason: 'must be an integer >= 1' });
  if (!spec.grid && !spec.points) fields.push({ field: 'grid', reason: 'one of grid or points is required' });
  for (const k of Object.keys(spec)) if (!['name', 'description', 'priority', 'grid', 'points', 'protocol', 'estimator', 'criterion', 'scene'].includes(k)) fields.push({ field: k, reason: 'unknown key' });
  return fields;
}

http.createServer((req, res) => {
  const url = new URL(req.url, 'http://x');
  const p = url.pathname;
  let m;
  if (p === '/' || p === '/web' || p === '/web/') return serveStatic(res, 'index.html');
  if ((m = /^\/web\/(.+)$/.exec(p))) return serveStatic(res, m[1]);
  if (!p.startsWith('/api/') && p !== '/metrics' && p !== '/healthz') return serveStatic(res, p.slice(1));
  if (p === '/metrics') return send(res, 200, '# HELP wetsweep_workers Workers of the executor.\n# TYPE wetsweep_workers gauge\nwetsweep_workers 2\n', 'text/plain');
  if (p === '/api/studies' && req.method === 'POST') {
    let body = '';
    req.on('data', (c) => (body += c));
    req.on('end', () => {
      let spec;
      try { spec = JSON.parse(body); } catch (e) { return err(res, 400, 'malformed_json', `the body is not JSON: ${e.message}`); }
      const fields = validate(spec);
      if (fields.length) return err(res, 422, 'invalid_spec', `the spec has ${fields.length} error${fields.length > 1 ? 's' : ''}: ${fields.map((f) => `'${f.field}': ${f.reason}`).join('; ')}`, { fields });
      const id = studies.length + 7;
      studies.push({ ...studies[2], id, name: spec.name, status: 'queued', message: '' });
      send(res, 201, { id, name: spec.name, status: 'queued', priority: 1, points_total: 60, links: { self: `/api/studies/${id}` } });
    });
    return;
  }
  if (req.method !== 'GET' && req.method !== 'DELETE') return err(res, 405, 'method_not_allowed', 'no');
  if (p === '/api/studies') return send(res, 200, { studies });
  if ((m = /^\/api\/studies\/(\d+)$/.exec(p))) {
    const s = studies.find((x) => x.id === Number(m[1]));
    if (!s) return err(res, 404, 'not_found', `no study ${m[1]}`, { field: 'id' });
    if (req.method === 'DELETE') {
      if (['complete', 'failed'].includes(s.status)) return err(res, 409, 'conflict', `study ${s.id} is ${s.status}`);
      s.status = 'canceled'; s.message = 'canceled by the user';
      return send(res, 202, s);
    }
    return send(res, 200, s);
  }
  if ((m = /^\/api\/studies\/(\d+)\/points$/.exec(p))) return send(res, 200, { study_id: Number(m[1]), points: Number(m[1]) === 7 ? points.map(({ run_ids, ...x }) => x) : [] });
  if ((m = /^\/api\/studies\/(\d+)\/points\/(\d+)\/runs$/.exec(p))) {
    const pt = points.find((x) => x.id === Number(m[2]));
    if (!pt) return err(res, 404, 'not_found', `no point ${m[2]}`, { field: 'pid' });
    return send(res, 200, { study_id: 7, point_id: pt.id, runs: pt.run_ids.map((id) => { const { series, ...r } = runs.get(id); return r; }) });
  }
  if ((m = /^\/api\/runs\/(\d+)$/.exec(p))) {
    const r = runs.get(Number(m[1]));
    if (!r) return err(res, 404, 'not_found', `no run ${m[1]}`, { field: 'rid' });
    const { series, round, ...rest } = r;
    const withSeries = ['1', 'true'].includes(url.searchParams.get('series'));
    return send(res, 200, withSeries ? { ...rest, series } : rest);
  }
  if ((m = /^\/api\/studies\/(\d+)\/fit$/.exec(p))) {
    if (Number(m[1]) !== 7) return err(res, 404, 'no_fit', 'no point of the study has a bracketed estimate yet');
    return send(res, 200, fitReport());
  }
  if (p === '/healthz') return send(res, 200, { status: 'ok', version: 'mock' });
  return err(res, 404, 'not_found', `no route ${p}`);
}).listen(PORT, '127.0.0.1', () => console.log(`mock API on http://127.0.0.1:${PORT}/ serving ${WEB}`));
