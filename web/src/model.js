// Reading the API's JSON (server/API.md) into what the views draw, in one place.
import { isNum, num } from './util.js';

export function studiesOf(d) {
  if (Array.isArray(d)) return d;
  return Array.isArray(d?.studies) ? d.studies : [];
}

// The list's pages (GET /api/studies newest first: order=desc, then before= the previous
// page's next), merged newest first, each study once: a study submitted between two polls
// pushes the first page's oldest into the second page, so pages may overlap but leave no gap.
// next: the before= of the page after the last one (null: none).
export function studyPages(pages) {
  const byId = new Map();
  for (const page of pages) for (const s of studiesOf(page)) if (!byId.has(s.id)) byId.set(s.id, s);
  const last = pages.length ? pages[pages.length - 1] : null;
  const next = Number.isInteger(last?.next) ? last.next : null;
  return { studies: [...byId.values()].sort((a, b) => b.id - a.id), next };
}

const PROGRESS_KEYS = [
  'points_total', 'points_done', 'points_complete', 'points_failed', 'points_running',
  'runs_done', 'runs_running', 'runs_queued', 'runs_failed', 'cpu_s',
];

// What is still to come; null while there is no estimate.
const ESTIMATE_KEYS = ['runs_expected', 'runs_to_go', 'remaining_cpu_s', 'remaining_s'];

// The progress of a study; the estimates (ESTIMATE_KEYS) are null while there are none.
export function progressOf(s) {
  const src = s?.progress && typeof s.progress === 'object' ? s.progress : {};
  const p = {};
  for (const k of PROGRESS_KEYS) p[k] = isNum(src[k]) ? src[k] : 0;
  for (const k of ESTIMATE_KEYS) p[k] = isNum(src[k]) ? src[k] : null;
  p.workers = isNum(src.workers) ? src.workers : null;
  return p;
}

// Runs done out of those expected in all ("12 / ~40 runs"), or the done count alone.
export function runsText(p) {
  const finished = p.runs_done + p.runs_failed;
  return p.runs_expected === null ? `${finished} runs` : `${finished} / ~${Math.max(p.runs_expected, finished)} runs`;
}

// A study's time in Unix seconds ("created", "updated", "finished"), null when not yet.
export function time(obj, name) {
  const t = obj?.[`${name}_at_unix`];
  if (isNum(t)) return t;
  const iso = obj?.[`${name}_at`];
  if (typeof iso === 'string') {
    const ms = Date.parse(iso);
    if (Number.isFinite(ms)) return ms / 1000;
  }
  return null;
}

// A point with lo, hi taken out of its interval; an open upper bound is Infinity.
function normPoint(p) {
  const iv = Array.isArray(p.interval) ? p.interval : [p.lo, p.hi];
  return { ...p, lo: isNum(iv[0]) ? iv[0] : null, hi: isNum(iv[1]) ? iv[1] : Infinity };
}

export function pointsOf(d) {
  const pts = Array.isArray(d) ? d : Array.isArray(d?.points) ? d.points : [];
  return pts.map(normPoint).sort((a, b) => (a.idx ?? 0) - (b.idx ?? 0));
}

export function runsOf(d) {
  return Array.isArray(d) ? d : Array.isArray(d?.runs) ? d.runs : [];
}

// The runs drawn by default for a point: its finished runs, the decided ones first (flowing
// and arrested, nearest F_ex first), then the undecided ones, at most max; their ids.
export function defaultTraceRuns(runs, F_ex, max) {
  const F = isNum(F_ex) ? F_ex : null;
  const near = (r) => (F === null ? 0 : Math.abs(r.F - F));
  const done = runs.filter((r) => r.status === 'done');
  const decided = done.filter((r) => r.outcome === 'flowing' || r.outcome === 'arrested').sort((a, b) => near(a) - near(b));
  const other = done.filter((r) => !decided.includes(r)).sort((a, b) => near(a) - near(b));
  return [...decided, ...other].slice(0, max).map((r) => String(r.id));
}

// What the trace plot draws of each run that has a series: E_y(t), and beside it, when the
// run's series carries them (runs of older engines do not), E_y_star (E_y in the bed's
// centre-of-mass frame) and c1 (the cosine amplitude of v_y(x)); null for a column that is
// missing or not as long as t. Energies go on a log axis: values <= 0 become null.
export function traceOf(runs) {
  const column = (r, name, positive) => {
    const c = r.series[name];
    if (!Array.isArray(c) || c.length !== r.series.t.length) return null;
    return c.map((v) => (isNum(v) && (!positive || v > 0) ? v : null));
  };
  return runs
    .filter((r) => r.series && Array.isArray(r.series.t) && Array.isArray(r.series.E_y))
    .map((r) => ({
      id: r.id,
      F: r.F,
      outcome: r.outcome,
      status: r.status,
      t_decided: isNum(r.t_decided) && r.t_decided > 0 ? r.t_decided : null,
      t: r.series.t,
      E_y: r.series.E_y.map((v) => (isNum(v) && v > 0 ? v : null)),
      E_y_star: column(r, 'E_y_star', true),
      c1: column(r, 'c1', false),
    }));
}

// The survival curves of a point's observation_time (fraction of runs not yet called arrested
// against t, one per amplitude) as the survival plot draws them: at most max amplitudes, those
// nearest F_ex (as the report's plot), in increasing F. Each curve's points are the step
// function's values after each time (the two points of a drop at t become one: S after it),
// with the runs at risk then; censored: the marks where an undecided run left the count;
// near: F within 2% of F_ex (drawn thick). A curve without a usable point is left out.
export function survivalOf(obs, F_ex, max = 10) {
  const list = Array.isArray(obs?.survival) ? obs.survival : [];
  const curves = [];
  for (const c of list) {
    if (!isNum(c?.F) || !Array.isArray(c.t) || !Array.isArray(c.S) || c.t.length !== c.S.length) continue;
    const risk = Array.isArray(c.at_risk) && c.at_risk.length === c.t.length ? c.at_risk : null;
    const t = [], S = [], at_risk = [];
    c.t.forEach((x, i) => {
      if (!isNum(x) || !isNum(c.S[i])) return;
      const n = risk && isNum(risk[i]) ? risk[i] : null;
      if (t.length && t[t.length - 1] === x) {
        S[S.length - 1] = c.S[i];
        at_risk[at_risk.length - 1] = n;
      } else {
        t.push(x);
        S.push(c.S[i]);
        at_risk.push(n);
      }
    });
    if (!t.length) continue;
    const censored = (Array.isArray(c.censored) ? c.censored : [])
      .filter((m) => isNum(m?.t) && isNum(m?.S))
      .map((m) => ({ t: m.t, S: m.S }));
    curves.push({ F: c.F, runs: isNum(c.runs) ? c.runs : null, t, S, at_risk, censored });
  }
  const F = isNum(F_ex) && F_ex > 0 ? F_ex : null;
  if (F !== null) curves.sort((a, b) => Math.abs(Math.log(a.F / F)) - Math.abs(Math.log(b.F / F)));
  return curves
    .slice(0, max)
    .sort((a, b) => a.F - b.F)
    .map((c) => ({ ...c, near: F !== null && Math.abs(c.F / F - 1) <= 0.02 }));
}

// The value of a survival curve (survivalOf) at time x: S and the runs at risk after the last
// point at or before x; null beyond the curve's end.
export function survivalAt(c, x) {
  if (!c.t.length || x > c.t[c.t.length - 1] || x < c.t[0]) return null;
  let i = 0;
  while (i + 1 < c.t.length && c.t[i + 1] <= x) i++;
  return { S: c.S[i], at_risk: c.at_risk[i] };
}

// The convergence check's drift against its allowance (observation_time, server/API.md):
// "+0.91%, within half the tolerance 1.5%"; '' before the check.
export function driftText(obs) {
  if (!obs || !isNum(obs.drift)) return '';
  const allowed = isNum(obs.drift_allowed) ? `half the tolerance ${num(100 * obs.drift_allowed, 2)}%` : 'its allowance';
  return `${obs.drift >= 0 ? '+' : ''}${num(100 * obs.drift, 2)}%, ${obs.converged ? 'within' : 'more than'} ${allowed}`;
}

// How a point's horizon moved (observation_time.doublings, server/API.md): '' while it is t_max.
export function doublingsText(obs) {
  const d = Array.isArray(obs?.doublings) ? obs.doublings.filter((x) => isNum(x?.from) && isNum(x?.to) && isNum(x?.drift)) : [];
  if (!d.length) return '';
  return 'the horizon doubled: ' +
    d.map((x) => `F_arr(${num(x.from, 5)}) drifted ${x.drift >= 0 ? '+' : ''}${num(100 * x.drift, 2)}% by ${num(x.to, 5)}`).join(', ');
}

// The point's part in its study's location prior (location_prior of GET .../points/{pid},
// server/API.md), one sentence as the report has it; '' without one. pt: the point's row
// (L, F_ex, bracketed), for how far its own F_ex landed from the prediction.
export function priorText(prior, pt) {
  if (!prior || typeof prior !== 'object') return '';
  if (prior.role === 'pilot') return "A pilot of the study's location prior: started from F_guess; its F_ex predicts the study's other points.";
  if (!prior.frozen) return "Location prior: waiting for the study's pilots.";
  if (!isNum(prior.F_ex)) return `Location prior: ${prior.note || 'no prediction; started from F_guess'}.`;
  const L = isNum(pt?.L) ? pt.L : null;
  const FL = isNum(prior.F_ex_L) ? prior.F_ex_L : L !== null ? prior.F_ex * L : null;
  let t = `Started from the study's location prior: ${FL !== null ? `F_ex L = ${num(FL, 5)}` : `F_ex = ${num(prior.F_ex, 5)}`} predicted` +
    ` (±${num(100 * (prior.rel_error ?? 0), 2)}%, ${prior.model ?? '?'}, from ${prior.points ?? 0} points)`;
  if (pt && pt.bracketed !== false && isNum(pt.F_ex) && pt.F_ex > 0) {
    const measured = L !== null && FL !== null ? `${num(pt.F_ex * L, 5)}` : `${num(pt.F_ex, 5)}`;
    t += `; the point measured ${measured}, ${num(100 * (pt.F_ex / prior.F_ex - 1), 2)}% from it`;
  }
  return `${t}.`;
}

export const PARAMS = ['L', 'h', 'E_cb', 's_cb'];

export function pointLabel(p) {
  return PARAMS.map((k) => `${k} = ${isNum(p[k]) ? Number(p[k].toPrecision(6)) : '?'}`).join(', ');
}

const PARAM_LABEL = { L: 'L  [d]', h: 'h  [d]', E_cb: 'E_cb  [m g d]', s_cb: 's_cb  [d]' };
const SYMBOL = { 'a~': 'ã', 'b~': 'b̃', 'a~chi': 'ã χ', chi: 'χ', 'C_U dh': 'C_U δh' };

function linspace(a, b, n) {
  if (!(b > a)) return [a];
  return Array.from({ length: n }, (_, i) => a + ((b - a) * i) / (n - 1));
}

const same = (a, b) => isNum(a) && isNum(b) && Math.abs(a - b) <= 1e-9 * Math.max(Math.abs(a), Math.abs(b), 1e-300);

// The fixed parameters of a section as [[name, value]] (the report gives pairs or an object).
function fixedPairs(f) {
  if (Array.isArray(f)) return f.map((x) => (Array.isArray(x) ? x : [x.name ?? x.key, x.value])).filter((x) => x[0] !== undefined);
  if (f && typeof f === 'object') return Object.entries(f);
  return [];
}

function constant(fit, name) {
  return (fit?.constants || []).find((c) => c.name === name) || null;
}
const val = (c) => (c && isNum(c.value) ? c.value : null);

// GET /api/studies/{id}/fit answers with the fit report itself (orchestrator/measure/fit_json.hpp: models,
// sections, consistency, interpretation, collapse, ...), with studies, points and
// points_bracketed beside it (server/API.md). Read into what the study view draws:
//   { sections: [{key, title, caption, xLabel, points: [{x, F_ex, lo, hi}], line: [{x, y}]}],
//     collapse: [{label, points: [{pred, meas, lo, hi}]}],
//     finiteSize: [see finiteSizeOf],
//     constants: [{model, name, value, error, lo95, hi95, note}], verdict, consistent, notes }
export function fitOf(d, studyPoints = []) {
  if (!d || typeof d !== 'object') return null;
  const fits = Array.isArray(d.models) ? d.models : Array.isArray(d.fits) ? d.fits : [];
  const byModel = (m) => fits.find((f) => f.model === m) || null;
  let sections = Array.isArray(d.sections) ? d.sections : fits.filter((f) => String(f.model || '').startsWith('section'));
  sections = sections.map((sec, k) => sectionOf(sec, k, studyPoints));
  const naive = byModel('naive');
  const master = byModel('master');
  const constants = [];
  // A model none of whose constants these points identify (a section of L alone fixes neither
  // the master nor the naive model) is named in a note, not listed as rows of 'not identified':
  // the page leads with the fits the study does make.
  const unidentified = [];
  for (const [model, fit] of [['master', master], ['naive', naive]]) {
    const rows = (fit?.constants || []).map((c) => constOf(model, c, fit));
    if (rows.length && rows.every((r) => r.value === null)) unidentified.push(model);
    else constants.push(...rows);
  }
  // The interpretation: nu and C_U dh from the stated C_f, and from the measured one.
  const interp = d.interpretation || {};
  const stated = isNum(interp.C_f) ? `with the stated C_f = ${num(interp.C_f, 3)}` : '';
  const meas = interp.measured || {};
  const measNote = isNum(meas.n) && meas.n > 0 ? `from C_f measured at ${meas.n} points` : 'from the measured C_f';
  for (const [c, note] of [[interp.nu, stated], [interp.C_U_dh, stated], [meas.C_f, measNote], [meas.nu, measNote], [meas.C_U_dh, measNote]]) {
    if (c && typeof c === 'object' && c.identified !== false && isNum(c.value)) {
      constants.push(constOf(interp.available === false ? 'interpretation (n/a)' : 'interpretation', c, { formula: 'a = 4 ν / C_f, b = 2 C_U δh / C_f' }, note));
    }
  }
  const cons = d.consistency || {};
  const verdict = typeof cons === 'string' ? cons : cons.verdict || '';
  // Green when the master model fits its points (p of chi2 not small), red when it does not.
  const pm = isNum(cons.p_fit_master) ? cons.p_fit_master : master?.p_fit;
  const consistent = isNum(pm) ? pm >= 0.01 : undefined;
  const notes = [];
  if (master && !unidentified.includes('master')) notes.push(fitSummary('master', master));
  if (naive && !unidentified.includes('naive')) notes.push(fitSummary('naive', naive));
  if (unidentified.length) notes.push(`not identified by these points: the ${unidentified.join(' and the ')} model`);
  if (interp.message) notes.push(interp.message);
  if (Array.isArray(d.excluded) && d.excluded.length) notes.push(`left out: ${d.excluded.join('; ')}`);
  const collapse = collapseOf(d, sections, studyPoints);
  const finiteSize = finiteSizeOf(d, studyPoints);
  return { sections, collapse, finiteSize, constants, unidentified, verdict, naiveRejected: !!cons.naive_rejected, compared: !!cons.compared, consistent, notes };
}

function constOf(model, c, fit, note = '') {
  const ok = c.identified !== false && isNum(c.value);
  return {
    model,
    formula: fit?.formula || '',
    name: SYMBOL[c.name] || c.name,
    value: ok ? c.value : null,
    error: c.has_error !== false && isNum(c.stderr ?? c.std_error) ? c.stderr ?? c.std_error : null,
    lo95: isNum(c.lo95) ? c.lo95 : null,
    hi95: isNum(c.hi95) ? c.hi95 : null,
    note: ok ? note : 'not identified',
  };
}

function fitSummary(name, f) {
  const parts = [`${name}: ${f.formula || ''}`];
  if (isNum(f.n_used)) parts.push(`${f.n_used} points`);
  if (isNum(f.chi2_red)) parts.push(`χ²/dof = ${num(f.chi2_red, 3)} (dof ${f.dof})`);
  if (isNum(f.p_fit)) parts.push(`p = ${num(f.p_fit, 2)}`);
  if (f.message) parts.push(f.message);
  return parts.join(', ');
}

// One section: its points (every study point that shares the fixed parameters, so that an
// unbracketed one shows as a bound), and the fitted F_ex L = intercept + slope x drawn as
// F_ex = (intercept + slope x) / L.
function sectionOf(sec, k, studyPoints) {
  const info = sec;
  const varied = info.varied || String(sec.model || '').replace(/^section:/, '') || 'x';
  const fixed = fixedPairs(info.fixed);
  const used = new Set((sec.used_ids || []).map(String));
  const resid = new Map((sec.residuals || []).map((r) => [String(r.id), r]));
  const matches = (p) =>
    fixed.every(([name, v]) => {
      if (name === 'E_cb/s_cb') return isNum(p.E_cb) && isNum(p.s_cb) && p.s_cb > 0 && same(p.E_cb / p.s_cb, v);
      // The box (H, or H/h along h), from the point's H (a daemon older than the box in
      // sections sends none: then the parameters alone decide).
      if ((name === 'H' || name === 'H/h') && !isNum(p.H)) return true;
      if (name === 'H/h') return isNum(p.h) && p.h > 0 && same(p.H / p.h, v);
      return same(p[name], v);
    });
  let members = studyPoints.filter((p) => used.has(String(p.id)) || resid.has(String(p.id)));
  if (fixed.length) {
    const extra = studyPoints.filter((p) => !members.includes(p) && matches(p));
    members = members.concat(extra);
  }
  const pts = members.map((p) => ({ id: p.id, x: p[varied], F_ex: p.F_ex, lo: p.lo, hi: p.hi, L: p.L }));
  const fixedText = fixed.map(([n, v]) => `${n} = ${num(v, 4)}`).join(', ');
  const xs = pts.map((p) => p.x).filter(isNum);
  const icpt = val(constant(sec, 'intercept'));
  const slope = val(constant(sec, 'slope'));
  let line = [];
  if ((icpt !== null || slope !== null) && xs.length) {
    const lx = Array.isArray(sec.line?.x) ? sec.line.x.filter(isNum) : [];
    const lo = lx.length === 2 ? Math.min(...lx) : Math.min(...xs);
    const hi = lx.length === 2 ? Math.max(...lx) : Math.max(...xs);
    const pad = 0.04 * (hi - lo);
    const Lfix = (fixed.find(([n]) => n === 'L') || [])[1] ?? pts.find((p) => isNum(p.L))?.L;
    line = linspace(lo - pad, hi + pad, varied === 'L' ? 80 : 2)
      .map((x) => {
        const L = varied === 'L' ? x : Lfix;
        return { x, y: isNum(L) && L > 0 ? ((icpt || 0) + (slope || 0) * x) / L : null };
      })
      .filter((p) => isNum(p.y));
  }
  const capParts = [];
  if (sec.formula) capParts.push(`fit ${sec.formula}`);
  const cs = (sec.constants || []).filter((c) => c.identified !== false && isNum(c.value));
  if (cs.length) capParts.push(cs.map((c) => `${c.name} = ${fmtErr(c)}`).join(', '));
  if (isNum(sec.chi2_red)) capParts.push(`χ²/dof = ${num(sec.chi2_red, 3)}`);
  if (sec.mean && isNum(sec.mean.value)) capParts.push(`weighted mean F_ex L = ${fmtErr(sec.mean)}`);
  const sz = sec.slope_zero || {};
  if (sz.verdict || info.slope_verdict) capParts.push(sz.verdict || info.slope_verdict);
  if (sec.message) capParts.push(sec.message);
  return {
    key: `${sec.model || varied}|${fixedText}|${k}`,
    title: `${varied} varied${fixedText ? ` at ${fixedText}` : ''}`,
    caption: capParts.join('; '),
    xLabel: PARAM_LABEL[varied] || varied,
    varied,
    points: pts,
    line,
    lineLabel: `fit (F_ex L linear in ${varied})`,
  };
}

function fmtErr(c) {
  const se = c.stderr ?? c.std_error;
  if (c.has_error && isNum(se) && se > 0) {
    const e = Number(se.toPrecision(2));
    const decimals = Math.max(0, Math.min(8, 1 - Math.floor(Math.log10(e || 1))));
    return `${c.value.toFixed(decimals)} ± ${e.toFixed(decimals)}`;
  }
  return num(c.value, 4);
}

// The collapse: measured F_ex L against the master prediction, grouped by the first section
// each point belongs to.
function collapseOf(d, sections, studyPoints) {
  const list = Array.isArray(d.collapse) ? d.collapse : [];
  const sectionOfId = new Map();
  for (const s of sections) for (const p of s.points) if (!sectionOfId.has(String(p.id))) sectionOfId.set(String(p.id), `${s.varied} varied`);
  const byId = new Map(studyPoints.map((p) => [String(p.id), p]));
  const groups = new Map();
  for (const c of list) {
    if (!isNum(c.prediction)) continue;
    const sp = byId.get(String(c.id)) || {};
    const L = isNum(c.L) ? c.L : sp.L;
    const meas = isNum(c.y) ? c.y : isNum(sp.F_ex) && isNum(L) ? sp.F_ex * L : null;
    const lo = isNum(c.y_lo) ? c.y_lo : isNum(sp.lo) && isNum(L) ? sp.lo * L : null;
    const hi = isNum(c.y_hi) ? c.y_hi : isNum(sp.hi) && isNum(L) ? sp.hi * L : null;
    const label = sectionOfId.get(String(c.id)) || 'other points';
    if (!groups.has(label)) groups.set(label, []);
    groups.get(label).push({ id: c.id, pred: c.prediction, meas, lo, hi });
  }
  return [...groups.entries()].map(([label, points]) => ({ label, points }));
}

// The finite-size models (the fit report's finite_size, orchestrator/measure/fit_json.hpp): per section of
// L, F_ex L against x = 1/L at the points the fit used (their interval [lo L, hi L] from the
// study's points, else y -+ 1.96 sigma), the chosen curve with its 95% band, c0 and the verdict:
//   [{ key, title, caption, chosen, c0: {value, error, lo95, hi95} | null, dependsOnL,
//      points: [{id, x, L, y, lo, hi}], curve: [{x, y, lo, hi}] }]
export function finiteSizeOf(d, studyPoints = []) {
  const list = Array.isArray(d?.finite_size) ? d.finite_size : [];
  const byId = new Map(studyPoints.map((p) => [String(p.id), p]));
  return list.map((fs, k) => {
    const models = Array.isArray(fs.models) ? fs.models : [];
    const chosen = models.find((m) => m.model === fs.chosen) || models[0] || {};
    const points = (chosen.residuals || [])
      .filter((r) => isNum(r.x) && r.x > 0 && isNum(r.y))
      .map((r) => {
        const sp = byId.get(String(r.id));
        const L = 1 / r.x;
        const fromPoint = sp && isNum(sp.lo) && isNum(sp.hi) && isNum(sp.L);
        const half = isNum(r.sigma) ? 1.96 * r.sigma : null;
        return {
          id: r.id,
          x: r.x,
          L,
          y: r.y,
          lo: fromPoint ? sp.lo * sp.L : half === null ? null : r.y - half,
          hi: fromPoint ? sp.hi * sp.L : half === null ? null : r.y + half,
        };
      })
      .sort((a, b) => a.x - b.x);
    const curve = (Array.isArray(fs.band) ? fs.band : [])
      .filter((b) => isNum(b.inv_L) && isNum(b.y))
      .map((b) => ({ x: b.inv_L, y: b.y, lo: isNum(b.lo95) ? b.lo95 : null, hi: isNum(b.hi95) ? b.hi95 : null }));
    const fixed = fixedPairs(fs.fixed);
    const fixedText = fixed.map(([n, v]) => `${n} = ${num(v, 4)}`).join(', ');
    const c = fs.c0 && fs.c0.identified !== false && isNum(fs.c0.value) ? fs.c0 : null;
    const c0 = c
      ? { value: c.value, error: c.has_error !== false && isNum(c.stderr) ? c.stderr : null,
          lo95: isNum(c.lo95) ? c.lo95 : null, hi95: isNum(c.hi95) ? c.hi95 : null }
      : null;
    const caption = [];
    if (chosen.formula) caption.push(`chosen: ${chosen.formula}`);
    if (c0) caption.push(`c0 (L → ∞) = ${fmtErr(c)}${c0.lo95 !== null && c0.hi95 !== null ? ` [${num(c0.lo95, 4)}, ${num(c0.hi95, 4)}]` : ''}`);
    if (fs.choice) caption.push(fs.choice);
    if (fs.verdict) caption.push(fs.verdict);
    return {
      key: `finite_size|${fixedText}|${k}`,
      title: `F_ex L against 1/L${fixedText ? ` at ${fixedText}` : ''}`,
      caption: caption.join('; '),
      chosen: fs.chosen || chosen.model || '',
      formula: chosen.formula || '',
      c0,
      dependsOnL: fs.depends_on_L?.tested ? !!fs.depends_on_L.depends : null,
      points,
      curve,
    };
  });
}
