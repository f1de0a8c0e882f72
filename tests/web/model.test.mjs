// Unit tests of the web page's model (web/src/model.js): how the API's JSON becomes what the
// views draw. node's built-in runner, no browser: `node --test tests/web/` (ctest web_unit).
// The inputs are small answers in the shapes server/API.md documents; every expected value is
// worked out by hand in the comments beside it.
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { ceilingMarkOf } from '../../web/src/ceiling.js';
import { studiesOf, studyPages, progressOf, runsText, time, pointsOf, runsOf, pointLabel, fitOf, defaultTraceRuns, traceOf, survivalOf, survivalAt, driftText, doublingsText, priorText } from '../../web/src/model.js';

const close = (a, b, tol = 1e-12) => assert.ok(Math.abs(a - b) <= tol * Math.max(1, Math.abs(b)), `${a} != ${b}`);

test('lists: studies, runs and points from their answers, nothing from garbage', () => {
  const s = [{ id: 1 }];
  assert.deepEqual(studiesOf({ studies: s }), s);
  assert.deepEqual(studiesOf(s), s);
  assert.deepEqual(studiesOf({ error: {} }), []);
  assert.deepEqual(studiesOf(null), []);
  assert.deepEqual(runsOf({ runs: [{ id: 5 }] }), [{ id: 5 }]);
  assert.deepEqual(runsOf(undefined), []);
});

test('progress: missing counts are 0, remaining_s is null without an estimate', () => {
  const p = progressOf({ progress: { points_total: 4, points_done: 3, runs_done: 'x', cpu_s: 12.5 } });
  assert.equal(p.points_total, 4);
  assert.equal(p.points_done, 3);
  assert.equal(p.runs_done, 0);
  assert.equal(p.runs_failed, 0);
  assert.equal(p.cpu_s, 12.5);
  assert.equal(p.remaining_s, null);
  assert.equal(progressOf({ progress: { remaining_s: 0 } }).remaining_s, 0, 'zero is an estimate');
  assert.equal(progressOf({}).points_total, 0);
  assert.equal(p.runs_expected, null);
  assert.equal(p.runs_to_go, null);
});

test('runs: finished out of expected, or finished alone without an estimate', () => {
  assert.equal(runsText(progressOf({ progress: { runs_done: 10, runs_failed: 2, runs_expected: 40 } })), '12 / ~40 runs');
  assert.equal(runsText(progressOf({ progress: { runs_done: 3 } })), '3 runs');
  // an expectation below what is already done is shown as the done count
  assert.equal(runsText(progressOf({ progress: { runs_done: 7, runs_expected: 5 } })), '7 / ~7 runs');
});

test('time: Unix seconds first, else the ISO string, else null', () => {
  assert.equal(time({ created_at_unix: 1700000000.5, created_at: '2000-01-01T00:00:00Z' }, 'created'), 1700000000.5);
  // 2026-01-02 03:04:05 UTC: 20455 days after 1970-01-01 (56 years, 14 of them leap, + 1 day)
  // = 20455 * 86400 + 3 * 3600 + 4 * 60 + 5 = 1767323045.
  assert.equal(time({ finished_at: '2026-01-02T03:04:05Z' }, 'finished'), 1767323045);
  assert.equal(time({ finished_at: null, finished_at_unix: null }, 'finished'), null);
  assert.equal(time({ updated_at: 'not a date' }, 'updated'), null);
});

test('points: the interval split into lo and hi, an open bound is Infinity, sorted by idx', () => {
  const pts = pointsOf({
    points: [
      { id: 12, idx: 2, interval: [0.8, null] },
      { id: 10, idx: 0, interval: [1.2, 1.4] },
      { id: 11, idx: 1, lo: 2, hi: 3 },
      { id: 13, idx: 3 },
    ],
  });
  assert.deepEqual(pts.map((p) => p.id), [10, 11, 12, 13]);
  assert.deepEqual([pts[0].lo, pts[0].hi], [1.2, 1.4]);
  assert.deepEqual([pts[1].lo, pts[1].hi], [2, 3]);
  assert.deepEqual([pts[2].lo, pts[2].hi], [0.8, Infinity]);
  assert.deepEqual([pts[3].lo, pts[3].hi], [null, Infinity], 'nothing known: no lower bound, open upper bound');
});

test('point label: six significant digits, ? for a missing parameter', () => {
  assert.equal(pointLabel({ L: 10, h: 1 / 3, s_cb: 0.0625 }), 'L = 10, h = 0.333333, E_cb = ?, s_cb = 0.0625');
});

// ---- the fit report ----
// Study points: an h section at L = 10, E_cb = 0.375, s_cb = 1/16 (ids 1-4, of which 4 is not
// bracketed), a point at another L (5), and a point with E_cb / s_cb = 6 (6).
const POINTS = [
  { id: 1, idx: 0, L: 10, h: 2, E_cb: 0.375, s_cb: 0.0625, F_ex: 0.5, lo: 0.45, hi: 0.55 },
  { id: 2, idx: 1, L: 10, h: 3, E_cb: 0.375, s_cb: 0.0625, F_ex: 0.65, lo: 0.6, hi: 0.7 },
  { id: 3, idx: 2, L: 10, h: 4, E_cb: 0.375, s_cb: 0.0625, F_ex: 0.8, lo: 0.7, hi: 0.9 },
  { id: 4, idx: 3, L: 10, h: 5, E_cb: 0.375, s_cb: 0.0625, F_ex: null, lo: 0.9, hi: Infinity },
  { id: 5, idx: 4, L: 20, h: 5, E_cb: 0.375, s_cb: 0.0625, F_ex: 0.4, lo: 0.38, hi: 0.42 },
  { id: 6, idx: 5, L: 10, h: 5, E_cb: 0.5, s_cb: 0.5 / 6, F_ex: 1.1, lo: 1.0, hi: 1.2 },
];
const c = (name, value, stderr, extra = {}) => ({ name, value, stderr, lo95: value - 2 * stderr, hi95: value + 2 * stderr, identified: true, has_error: true, ...extra });
// The answer of GET /api/studies/{id}/fit: the report itself, studies and counts beside it.
const REPORT = {
  studies: [7],
  points: 6,
  points_bracketed: 5,
  points_given: 5,
  points_used: 5,
  excluded: ['point 4: hi = inf'],
  models: [
    { model: 'naive', formula: 'F_ex L = a E_cb + b h', n_used: 5, constants: [c('a', 6.1, 0.3), c('b', 0.55, 0.05)], dof: 3, chi2_red: 4.2, p_fit: 0.006 },
    {
      model: 'master', formula: 'F_ex L = (1 + chi h / s_cb) a~ E_cb + b~ h', n_used: 5, dof: 2, chi2_red: 0.9, p_fit: 0.41,
      constants: [c('a~', 5.9, 0.2), c('chi', 0.004, 0.001), c('b~', 0.5, 0, { has_error: false }), { name: 'a~chi', value: null, identified: false }],
    },
  ],
  sections: [
    {
      model: 'section:h', formula: 'F_ex L = intercept + slope h', varied: 'h', fixed: { L: 10, E_cb: 0.375, s_cb: 0.0625 },
      used_ids: [1, 2], residuals: [{ id: 3, residual: 0.1 }], chi2_red: 1.2345,
      constants: [c('intercept', 2.345, 0.0123), c('slope', 1.5, 0.25)], line: { x: [2, 4] },
    },
    {
      model: 'section:L', formula: 'F_ex L = intercept + slope L', varied: 'L', fixed: { h: 5, E_cb: 0.375, s_cb: 0.0625 },
      used_ids: [4, 5], residuals: [], constants: [c('intercept', 8, 1), c('slope', 0, 0.1)], line: { x: [10, 20] },
      mean: c('mean', 8.04, 0.5), slope_zero: { tested: true, verdict: 'slope consistent with zero' },
    },
    {
      model: 'section:s_cb', varied: 's_cb', fixed: [['L', 10], ['h', 5], ['E_cb/s_cb', 6]],
      used_ids: [], residuals: [], constants: [], line: null, message: 'too few points',
    },
  ],
  consistency: { compared: true, naive_rejected: true, verdict: 'the naive model is rejected', p_fit_master: 0.41 },
  interpretation: {
    available: true, C_f: 0.5, message: 'from the master fit',
    nu: c('nu', 0.74, 0.03), C_U_dh: c('C_U dh', 0.125, 0.01),
    measured: { n: 3, C_f: c('C_f', 0.47, 0.02), nu: { name: 'nu', value: null, identified: false }, C_U_dh: { name: 'C_U dh', value: 0.13, identified: true, has_error: false } },
  },
  collapse: [
    { id: 1, L: 10, y: 5, y_lo: 4.5, y_hi: 5.5, prediction: 5.1 },
    { id: 5, prediction: 8.2 },                 // y and its bars from the study point: 0.4 * 20 = 8, 7.6, 8.4
    { id: 99, L: 10, y: 3, prediction: 'n/a' }, // no prediction: left out
    { id: 6, L: 10, y: 11, prediction: 10.5 },  // in the s_cb section only (by E_cb / s_cb); bars from the point
  ],
};

test('fit: null without an answer', () => {
  assert.equal(fitOf(null, POINTS), null);
  assert.equal(fitOf('no', POINTS), null);
});

test('fit: a section holds its used points, its residual points and the unbracketed ones at its fixed parameters', () => {
  const fit = fitOf(REPORT, POINTS);
  assert.equal(fit.sections.length, 3);
  const [h, L, s] = fit.sections;
  // h section: used 1, 2; residual 3; 4 matches L = 10, E_cb = 0.375, s_cb = 0.0625 (a bound);
  // 5 is at L = 20 and 6 at E_cb = 0.5: not in it.
  assert.deepEqual(h.points.map((p) => p.id), [1, 2, 3, 4]);
  assert.deepEqual(h.points.map((p) => p.x), [2, 3, 4, 5]);
  assert.deepEqual([h.points[3].lo, h.points[3].hi, h.points[3].F_ex], [0.9, Infinity, null]);
  assert.equal(h.title, 'h varied at L = 10, E_cb = 0.375, s_cb = 0.0625');
  assert.equal(h.xLabel, 'h  [d]');
  assert.equal(h.varied, 'h');
  // L section: 4 and 5 used; nothing else has h = 5, E_cb = 0.375, s_cb = 0.0625.
  assert.deepEqual(L.points.map((p) => p.id), [4, 5]);
  // s_cb section, fixed given as pairs with the linked ratio: L = 10, h = 5 and E_cb / s_cb = 6
  // hold for point 4 (0.375 / 0.0625) and point 6 (0.5 / (0.5 / 6)).
  assert.deepEqual(s.points.map((p) => p.id), [4, 6]);
  assert.equal(s.title, 's_cb varied at L = 10, h = 5, E_cb/s_cb = 6');
  assert.deepEqual(s.line, [], 'no constants: no line');
  // Keys are distinct, so the view keeps one plot per section.
  assert.equal(new Set(fit.sections.map((x) => x.key)).size, 3);
});

test('fit: the section line is F_ex = (intercept + slope x) / L over the line range padded by 4%', () => {
  const [h, L] = fitOf(REPORT, POINTS).sections;
  // h: x from 2 to 4, pad 0.04 * 2 = 0.08: x = 1.92 and 4.08; L = 10;
  // y = (2.345 + 1.5 * 1.92) / 10 = 0.5225, (2.345 + 1.5 * 4.08) / 10 = 0.8465.
  assert.equal(h.line.length, 2);
  close(h.line[0].x, 1.92);
  close(h.line[1].x, 4.08);
  close(h.line[0].y, 0.5225);
  close(h.line[1].y, 0.8465);
  // L varied: 80 points from 10 - 0.4 to 20 + 0.4, y = (8 + 0 L) / L, a hyperbola.
  assert.equal(L.line.length, 80);
  close(L.line[0].x, 9.6);
  close(L.line[79].x, 20.4);
  close(L.line[0].y, 8 / 9.6);
  close(L.line[79].y, 8 / 20.4);
  close(L.line[40].y, 8 / L.line[40].x);
});

test('fit: a section caption says the fit, its constants with errors, chi2 and verdicts', () => {
  const [h, L, s] = fitOf(REPORT, POINTS).sections;
  // intercept 2.345 +- 0.0123: the error to 2 digits (0.012) and the value to 3 decimals.
  // slope 1.5 +- 0.25: 2 digits of the error are 0.25, so 2 decimals; chi2/dof to 3 digits.
  // L: mean 8.04 +- 0.5 -> 0.50, 2 decimals.
  assert.equal(h.caption, 'fit F_ex L = intercept + slope h; intercept = 2.345 ± 0.012, slope = 1.50 ± 0.25; χ²/dof = 1.23');
  assert.match(L.caption, /; weighted mean F_ex L = 8\.04 ± 0\.50; /);
  assert.match(L.caption, /slope consistent with zero$/);
  assert.equal(s.caption, 'too few points');
});

test('fit: constants of master then naive, then the interpretation; names as symbols', () => {
  const fit = fitOf(REPORT, POINTS);
  const rows = fit.constants.map((k) => [k.model, k.name, k.value, k.error]);
  assert.deepEqual(rows, [
    ['master', 'ã', 5.9, 0.2],
    ['master', 'χ', 0.004, 0.001],
    ['master', 'b̃', 0.5, null],          // has_error false: no error shown
    ['master', 'ã χ', null, null],       // not identified
    ['naive', 'a', 6.1, 0.3],
    ['naive', 'b', 0.55, 0.05],
    ['interpretation', 'nu', 0.74, 0.03],
    ['interpretation', 'C_U δh', 0.125, 0.01],
    ['interpretation', 'C_f', 0.47, 0.02], // measured nu is not identified: left out
    ['interpretation', 'C_U δh', 0.13, null],
  ]);
  assert.equal(fit.constants[3].note, 'not identified');
  assert.equal(fit.constants[6].note, 'with the stated C_f = 0.5');
  assert.equal(fit.constants[8].note, 'from C_f measured at 3 points');
  assert.equal(fit.constants[0].formula, 'F_ex L = (1 + chi h / s_cb) a~ E_cb + b~ h');
  close(fit.constants[0].lo95, 5.5);
});

test('fit: the verdict, green while the master model fits (p >= 0.01), red when not, unknown without p', () => {
  const fit = fitOf(REPORT, POINTS);
  assert.equal(fit.verdict, 'the naive model is rejected');
  assert.equal(fit.consistent, true);
  assert.equal(fit.naiveRejected, true);
  assert.equal(fit.compared, true);
  const bad = fitOf({ ...REPORT, consistency: { ...REPORT.consistency, p_fit_master: 0.009 } }, POINTS);
  assert.equal(bad.consistent, false);
  // Without the consistency block's p, the master fit's own p decides (0.41).
  assert.equal(fitOf({ ...REPORT, consistency: { verdict: 'x' } }, POINTS).consistent, true);
  const none = fitOf({ models: [], sections: [] }, POINTS);
  assert.equal(none.consistent, undefined);
  assert.deepEqual(none.sections, []);
  assert.deepEqual(none.collapse, []);
  assert.deepEqual(none.constants, []);
});

test('fit: notes summarise each model, the interpretation and what was left out', () => {
  const notes = fitOf(REPORT, POINTS).notes;
  assert.deepEqual(notes, [
    'master: F_ex L = (1 + chi h / s_cb) a~ E_cb + b~ h, 5 points, χ²/dof = 0.9 (dof 2), p = 0.41',
    'naive: F_ex L = a E_cb + b h, 5 points, χ²/dof = 4.2 (dof 3), p = 0.006',
    'from the master fit',
    'left out: point 4: hi = inf',
  ]);
});

test('fit: the collapse groups points by the first section holding them, measured values from the point when missing', () => {
  const groups = fitOf(REPORT, POINTS).collapse;
  assert.deepEqual(groups.map((g) => g.label), ['h varied', 'L varied', 's_cb varied']);
  assert.deepEqual(groups[0].points, [{ id: 1, pred: 5.1, meas: 5, lo: 4.5, hi: 5.5 }]);
  // Point 5 (L = 20, F_ex 0.4 in [0.38, 0.42]): 8, [7.6, 8.4].
  const p5 = groups[1].points[0];
  assert.equal(p5.id, 5);
  close(p5.meas, 8);
  close(p5.lo, 7.6);
  close(p5.hi, 8.4);
  assert.deepEqual(groups[2].points, [{ id: 6, pred: 10.5, meas: 11, lo: 10, hi: 12 }]);
  // A point in no section goes to "other points".
  const other = fitOf({ ...REPORT, collapse: [{ id: 42, y: 1, prediction: 1 }] }, POINTS).collapse;
  assert.deepEqual(other, [{ label: 'other points', points: [{ id: 42, pred: 1, meas: 1, lo: null, hi: null }] }]);
});

test('default traces: finished runs only, decided ones first, nearest F_ex first, at most max', () => {
  const runs = [
    { id: 1, F: 1.0, status: 'done', outcome: 'arrested' },   // |F - 1.2| = 0.2
    { id: 2, F: 1.25, status: 'done', outcome: 'flowing' },   // 0.05
    { id: 3, F: 1.21, status: 'done', outcome: 'undecided' }, // 0.01, but undecided: after the decided
    { id: 4, F: 1.2, status: 'running', outcome: null },      // not finished: never by default
    { id: 5, F: 2.0, status: 'done', outcome: 'flowing' },    // 0.8
    { id: 6, F: 1.1, status: 'failed', outcome: null },
  ];
  assert.deepEqual(defaultTraceRuns(runs, 1.2, 12), ['2', '1', '5', '3']);
  assert.deepEqual(defaultTraceRuns(runs, 1.2, 2), ['2', '1']);
  // Without an estimate, the order of the list within each group.
  assert.deepEqual(defaultTraceRuns(runs, null, 12), ['1', '2', '5', '3']);
  assert.deepEqual(defaultTraceRuns([], 1, 12), []);
});

test('traces: E_y always, E_y_star and c1 only when the series carries them at full length', () => {
  const old = { id: 1, F: 1, outcome: 'arrested', status: 'done', t_decided: 30, series: { t: [0, 1, 2], E_y: [5, 0, -1], E_x: [1, 1, 1] } };
  const now = {
    id: 2, F: 1.3, outcome: 'flowing', status: 'done', t_decided: 0,
    series: { t: [0, 1, 2], E_y: [5, 6, 7], E_y_star: [4, 0, 6.5], c1: [0, -0.1, 0.3] },
  };
  const short = { id: 3, F: 1.1, status: 'running', series: { t: [0, 1, 2], E_y: [1, 2, 3], E_y_star: [1, 2], c1: 'x' } };
  const none = { id: 4, F: 1.2, status: 'queued' }; // no series yet: not drawn
  const [a, b, c, ...rest] = traceOf([old, now, short, none]);
  assert.equal(rest.length, 0);
  // An old run: E_y with the non-positive energies left out of the log axis, nothing else.
  assert.deepEqual(a.E_y, [5, null, null]);
  assert.equal(a.E_y_star, null);
  assert.equal(a.c1, null);
  assert.equal(a.t_decided, 30);
  // A new run: E_y* like E_y (0 left out), c1 on a linear axis keeps 0 and negative values.
  assert.deepEqual(b.E_y, [5, 6, 7]);
  assert.deepEqual(b.E_y_star, [4, null, 6.5]);
  assert.deepEqual(b.c1, [0, -0.1, 0.3]);
  assert.equal(b.t_decided, null, 'not decided: no mark');
  // Columns shorter than t, or not arrays, are not drawn.
  assert.equal(c.E_y_star, null);
  assert.equal(c.c1, null);
  assert.deepEqual([a.id, b.id, c.id], [1, 2, 3]);
});

test('finite size: points against 1/L with their intervals, the chosen curve and band, c0', () => {
  // A section of L at h = 5: points 1 (L = 10) and 2 (L = 20); the study gives point 1's
  // interval, point 2 is not in the study list so its bar is y -+ 1.96 sigma.
  const d = {
    finite_size: [{
      fixed: { h: 5, E_cb: 0.375, s_cb: 0.0625 },
      chosen: 'finite_size:1/L',
      choice: '1/L model: the 1/L^2 model cannot be fitted',
      verdict: 'F_ex L depends on L',
      c0: { name: 'c0', value: 12.5, stderr: 0.25, lo95: 12.0, hi95: 13.0, identified: true, has_error: true },
      depends_on_L: { tested: true, depends: true },
      models: [
        { model: 'finite_size:1/L', formula: 'F_ex L = c0 + c1 / L',
          residuals: [{ id: 2, x: 0.05, y: 12.9, sigma: 0.5 }, { id: 1, x: 0.1, y: 13.3, sigma: 0.5 }] },
        { model: 'finite_size:1/L^2', formula: 'F_ex L = c0 + c1 / L + c2 / L^2', residuals: [] },
      ],
      band: [{ inv_L: 0, y: 12.5, lo95: 12.0, hi95: 13.0 }, { inv_L: 0.1, y: 13.3, lo95: null, hi95: null }],
    }],
  };
  const study = [{ id: 1, L: 10, F_ex: 1.33, lo: 1.3, hi: 1.36 }];
  const [fs] = fitOf(d, study).finiteSize;
  assert.equal(fs.chosen, 'finite_size:1/L');
  assert.equal(fs.formula, 'F_ex L = c0 + c1 / L');
  assert.equal(fs.title, 'F_ex L against 1/L at h = 5, E_cb = 0.375, s_cb = 0.0625');
  assert.equal(fs.dependsOnL, true);
  assert.deepEqual(fs.c0, { value: 12.5, error: 0.25, lo95: 12.0, hi95: 13.0 });
  // Sorted by 1/L: point 2 first (L = 1 / 0.05 = 20), bar 12.9 -+ 1.96 * 0.5 = [11.92, 13.88];
  // point 1 from the study: [1.3 * 10, 1.36 * 10] = [13, 13.6].
  assert.equal(fs.points.length, 2);
  assert.equal(fs.points[0].id, 2);
  close(fs.points[0].L, 20);
  close(fs.points[0].lo, 11.92);
  close(fs.points[0].hi, 13.88);
  close(fs.points[1].lo, 13);
  close(fs.points[1].hi, 13.6);
  // The band: null bounds stay null (no error there), the curve keeps its value.
  assert.deepEqual(fs.curve, [{ x: 0, y: 12.5, lo: 12.0, hi: 13.0 }, { x: 0.1, y: 13.3, lo: null, hi: null }]);
  // c0 = 12.5 +- 0.25: the error 0.25 -> 2 significant digits, 2 decimals.
  assert.match(fs.caption, /c0 \(L → ∞\) = 12\.50 ± 0\.25 \[12, 13\]/);
  assert.match(fs.caption, /F_ex L depends on L/);
  // No finite_size key (an older daemon) or an empty list: nothing to draw.
  assert.deepEqual(fitOf({ models: [] }).finiteSize, []);
  assert.deepEqual(fitOf({ finite_size: [] }).finiteSize, []);
});

test('ceiling marker: strong when runs near F_ex touched, plain when only others did, none otherwise', () => {
  const near = ceilingMarkOf({ flag: 'near_F_ex', note: 'not measuring the model\'s F_ex' });
  assert.equal(near.text, '⚠ ceiling');
  assert.match(near.cls, /strong/);
  assert.equal(near.title, "not measuring the model's F_ex");
  const touched = ceilingMarkOf({ flag: 'touched', note: '' });
  assert.equal(touched.cls, 'ceiling-mark');
  assert.match(touched.title, /none near F_ex/);
  assert.equal(ceilingMarkOf({ flag: 'stray', note: '' }).text, 'ceiling (stray)');
  assert.equal(ceilingMarkOf({ flag: 'none', note: '' }), null);
  assert.equal(ceilingMarkOf({ flag: 'unknown' }), null);
  assert.equal(ceilingMarkOf(undefined), null);  // an older daemon
  assert.equal(ceilingMarkOf('near_F_ex'), null);
});

// observation_time.survival of a point (server/API.md): at F = 1.0 two runs, arrested at 40 and
// 100 (S = 1/2 then 0, the curve ends at the last horizon 120); at F = 1.2 one run undecided
// to 60 (censored there) and one called flowing (never leaves the count).
const SURVIVAL = {
  survival: [
    { F: 1.0, runs: 2, t: [0, 40, 40, 100, 100, 120], S: [1, 1, 0.5, 0.5, 0, 0], at_risk: [2, 2, 1, 1, 0, 0], censored: [] },
    { F: 1.2, runs: 2, t: [0, 120], S: [1, 1], at_risk: [2, 1], censored: [{ t: 60, S: 1 }] },
    { F: 1.4, runs: 1, t: [0, 50], S: [1] }, // t and S of different lengths: left out
  ],
};

test('survival: one step line per amplitude, a drop as one point, censoring marks, nearest F_ex first', () => {
  const c = survivalOf(SURVIVAL, 1.19);
  assert.equal(c.length, 2);
  assert.deepEqual(c[0], { F: 1.0, runs: 2, t: [0, 40, 100, 120], S: [1, 0.5, 0, 0], at_risk: [2, 1, 0, 0], censored: [], near: false });
  // |1.2 / 1.19 - 1| = 0.0084: within 2%, drawn thick.
  assert.deepEqual(c[1], { F: 1.2, runs: 2, t: [0, 120], S: [1, 1], at_risk: [2, 1], censored: [{ t: 60, S: 1 }], near: true });
  // At most one amplitude: the nearest F_ex on a log scale (|ln(1/1.05)| = 0.049 < |ln(1.2/1.05)| = 0.134).
  assert.deepEqual(survivalOf(SURVIVAL, 1.05, 1).map((x) => x.F), [1.0]);
  assert.deepEqual(survivalOf(SURVIVAL, 1.19, 1).map((x) => x.F), [1.2]);
  // No estimate: the first max in the answer's order, nothing thick.
  assert.deepEqual(survivalOf(SURVIVAL, null, 5).map((x) => [x.F, x.near]), [[1.0, false], [1.2, false]]);
  assert.deepEqual(survivalOf(null, 1), []);
  assert.deepEqual(survivalOf({ survival: 'x' }, 1), []);
});

test('survival: the value at t holds from a point to the next, null beyond the end', () => {
  const [c] = survivalOf(SURVIVAL, 1.0);
  assert.deepEqual(survivalAt(c, 0), { S: 1, at_risk: 2 });
  assert.deepEqual(survivalAt(c, 39.9), { S: 1, at_risk: 2 });
  assert.deepEqual(survivalAt(c, 40), { S: 0.5, at_risk: 1 }); // after the drop at 40
  assert.deepEqual(survivalAt(c, 99), { S: 0.5, at_risk: 1 });
  assert.deepEqual(survivalAt(c, 120), { S: 0, at_risk: 0 });
  assert.equal(survivalAt(c, 121), null);
});

// The list's pages newest first (GET /api/studies?order=desc&limit=3, then before=): study 10
// was submitted between the two polls, so the first page (10, 9, 8) now overlaps the second
// (before=8, fixed when it was loaded: 7, 6, 5); the merge holds each study once, newest
// first, and the next cursor is the last page's.
test('studies pages: merged newest first, each once, the last page\'s next', () => {
  const st = (id, status = 'queued') => ({ id, status });
  const first = { studies: [st(10), st(9, 'running'), st(8)], next: 8 };
  const second = { studies: [st(7), st(6), st(5)], next: 5 };
  const m = studyPages([first, second]);
  assert.deepEqual(m.studies.map((s) => s.id), [10, 9, 8, 7, 6, 5]);
  assert.equal(m.next, 5);
  assert.equal(m.studies[1].status, 'running');
  // Overlapping pages (the first page polled after one more submission): 8 appears once.
  const shifted = { studies: [st(11), st(10), st(9)], next: 9 };
  const third = { studies: [st(8), st(7), st(6)], next: 6 };
  assert.deepEqual(studyPages([shifted, third]).studies.map((s) => s.id), [11, 10, 9, 8, 7, 6]);
  assert.deepEqual(studyPages([first, { studies: [st(8), st(7)], next: null }]).studies.map((s) => s.id), [10, 9, 8, 7]);
  // The last page: no next; out of order answers are sorted, not trusted.
  assert.equal(studyPages([{ studies: [st(2), st(3), st(1)], next: null }]).next, null);
  assert.deepEqual(studyPages([{ studies: [st(2), st(3), st(1)], next: null }]).studies.map((s) => s.id), [3, 2, 1]);
  // Nothing usable: no studies, no next.
  assert.deepEqual(studyPages([]), { studies: [], next: null });
  assert.deepEqual(studyPages([{ error: {} }]), { studies: [], next: null });
  assert.equal(studyPages([{ studies: [st(4)], next: '3' }]).next, null);
});

test('fit: a model these points identify nothing of is a note, not rows of "not identified"', () => {
  // A section of L alone (one E_cb, one s_cb, one h): neither collapse model is fixed.
  const unfixed = (name) => ({ name, value: null, identified: false });
  const d = {
    models: [
      { model: 'master', formula: 'F_ex L = (1 + chi h / s_cb) a~ E_cb + b~ h', constants: ['a~', 'chi', 'b~', 'a~chi'].map(unfixed) },
      { model: 'naive', formula: 'F_ex L = a E_cb + b h', constants: ['a', 'b'].map(unfixed) },
    ],
    sections: [],
  };
  const fit = fitOf(d, []);
  assert.deepEqual(fit.constants, []);
  assert.deepEqual(fit.unidentified, ['master', 'naive']);
  assert.ok(fit.notes.includes('not identified by these points: the master and the naive model'), fit.notes.join(' | '));
  assert.ok(!fit.notes.some((n) => n.startsWith('master:')), 'no summary of a fit that fixed nothing');
});

test('convergence: the drift against half the tolerance, nothing before the check', () => {
  // drift 0.0091 = +0.91%; allowed 0.015 = 1.5%
  assert.equal(driftText({ converged: true, drift: 0.0091, drift_allowed: 0.015 }), '+0.91%, within half the tolerance 1.5%');
  // -0.02 = -2%, more than 1.5%: not converged
  assert.equal(driftText({ converged: false, drift: -0.02, drift_allowed: 0.015 }), '-2%, more than half the tolerance 1.5%');
  assert.equal(driftText({ converged: null, drift: null, drift_allowed: 0.015 }), '');
  assert.equal(driftText(null), '');
});

test('horizon: each doubling with the drift that made it, nothing at t_max', () => {
  assert.equal(doublingsText({ doublings: [] }), '');
  assert.equal(doublingsText(null), '');
  assert.equal(doublingsText({ doublings: [{ from: 'x' }] }), '');
  // drift 0.032 = +3.2% from 300 to 600, then 0.021 from 600 to 1200
  assert.equal(doublingsText({ doublings: [{ from: 300, to: 600, drift: 0.032 }, { from: 600, to: 1200, drift: 0.021 }] }),
    'the horizon doubled: F_arr(300) drifted +3.2% by 600, F_arr(600) drifted +2.1% by 1200');
});

test('location prior: pilot, waiting, no prediction, and a prediction with how far the point landed', () => {
  assert.equal(priorText(null, {}), '');
  assert.match(priorText({ role: 'pilot', frozen: false }, {}), /^A pilot of the study's location prior/);
  assert.equal(priorText({ role: 'predicted', frozen: false }, {}), "Location prior: waiting for the study's pilots.");
  assert.equal(priorText({ role: 'predicted', frozen: true, F_ex: null, note: 'no prediction (master): started from F_guess' }, {}),
    'Location prior: no prediction (master): started from F_guess.');
  // predicted F_ex 0.25 at L = 40: F_ex L = 10; measured 0.26: 10.4, 0.26 / 0.25 - 1 = +4%
  const prior = { role: 'predicted', frozen: true, F_ex: 0.25, F_ex_L: 10, rel_error: 0.021, model: 'finite_size:1/L', points: 2 };
  assert.equal(priorText(prior, { L: 40, F_ex: 0.26, bracketed: true }),
    "Started from the study's location prior: F_ex L = 10 predicted (±2.1%, finite_size:1/L, from 2 points); the point measured 10.4, 4% from it.");
  // not bracketed yet: the prediction only
  assert.equal(priorText(prior, { L: 40, F_ex: 0.26, bracketed: false }),
    "Started from the study's location prior: F_ex L = 10 predicted (±2.1%, finite_size:1/L, from 2 points).");
});
