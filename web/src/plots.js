// The dashboard's plots, drawn by uPlot: the phase boundary of a section, the master
// collapse, and E_y(t) traces. Error bars are drawn by a small uPlot plugin from the same
// scales (uPlot has scatter points and lines but no error bars of its own).
import uPlot from 'uplot';
import 'uplot/dist/uPlot.min.css';
import { isNum, num } from './util.js';
import { traceOf, survivalAt } from './model.js';

export const COLOURS = {
  flowing: '#1f6fb4',
  arrested: '#c8322d',
  undecided: '#8a8a8a',
  running: '#e69a1c',
  data: '#1b1b1b',
  fit: '#2a9d5c',
  diagonal: '#777777',
};
// Distinct colours for several sections drawn together.
export const PALETTE = ['#1f6fb4', '#c8322d', '#2a9d5c', '#8e44ad', '#e67e22', '#16a2b8', '#7f6a00', '#d63384'];

const FONT = '12px system-ui, -apple-system, "Segoe UI", Roboto, sans-serif';
const LABEL_FONT = 'bold 12px system-ui, -apple-system, "Segoe UI", Roboto, sans-serif';

function axis(label, extra = {}) {
  return {
    label,
    labelFont: LABEL_FONT,
    font: FONT,
    stroke: '#333',
    grid: { stroke: '#e6e6e6', width: 1 },
    ticks: { stroke: '#bbb', width: 1, size: 5 },
    ...extra,
  };
}

// Value formatter for linear axes: short, no float noise.
const linValues = (u, splits) => splits.map((v) => (v == null ? '' : num(v, 4)));
// Log axes: label powers of ten (and 2, 5 between them when there is room).
const logValues = (u, splits) =>
  splits.map((v) => {
    if (v == null || v <= 0) return '';
    const e = Math.log10(v);
    const m = v / 10 ** Math.floor(e + 1e-9);
    if (Math.abs(m - 1) < 1e-6) return Math.abs(e) <= 3 ? num(v, 1) : `1e${Math.round(e)}`;
    return splits.length <= 12 && (Math.abs(m - 2) < 1e-6 || Math.abs(m - 5) < 1e-6) ? num(v, 1) : '';
  });

// Range [lo, hi] of a set of values with a margin; linear or log.
function padRange(vals, log, includeZero = false) {
  const v = vals.filter((x) => isNum(x) && (!log || x > 0));
  if (includeZero && !log) v.push(0);
  if (!v.length) return log ? [1e-3, 1] : [0, 1];
  let lo = Math.min(...v), hi = Math.max(...v);
  if (log) {
    const a = Math.log10(lo), b = Math.log10(hi);
    const m = Math.max(0.1, 0.05 * (b - a));
    return [10 ** (a - m), 10 ** (b + m)];
  }
  if (lo === hi) {
    const d = lo === 0 ? 1 : Math.abs(lo) * 0.1;
    return [lo - d, hi + d];
  }
  const m = 0.08 * (hi - lo);
  return [includeZero && lo >= 0 ? Math.max(0, lo - m) : lo - m, hi + m];
}

// uPlot plugin: vertical error bars for the series given, from arrays lo[i], hi[i] aligned
// with the plot's x values. hi = Infinity (an open bound) is drawn to the top with an arrow.
function errorBars(bars) {
  return {
    hooks: {
      draw: [
        (u) => {
          const ctx = u.ctx;
          const { left, top, width, height } = u.bbox;
          ctx.save();
          ctx.setLineDash([]);
          ctx.beginPath();
          ctx.rect(left, top, width, height);
          ctx.clip();
          const px = uPlot.pxRatio;
          for (const b of bars) {
            const s = u.series[b.series];
            if (!s || !s.show) continue;
            ctx.strokeStyle = b.colour;
            ctx.fillStyle = b.colour;
            ctx.lineWidth = 1.5 * px;
            const xs = u.data[0];
            for (let i = 0; i < xs.length; i++) {
              const lo = b.lo[i], hi = b.hi[i];
              if (!isNum(lo) && !isNum(hi) && hi !== Infinity) continue;
              const x = Math.round(u.valToPos(xs[i], 'x', true));
              const ylo = isNum(lo) ? u.valToPos(lo, s.scale, true) : top + height;
              const open = hi === Infinity || (!isNum(hi) && hi !== undefined && hi !== null);
              const yhi = isNum(hi) ? u.valToPos(hi, s.scale, true) : top;
              const cap = 4 * px;
              ctx.beginPath();
              ctx.moveTo(x, ylo);
              ctx.lineTo(x, yhi);
              if (isNum(lo)) {
                ctx.moveTo(x - cap, ylo);
                ctx.lineTo(x + cap, ylo);
              }
              if (isNum(hi)) {
                ctx.moveTo(x - cap, yhi);
                ctx.lineTo(x + cap, yhi);
              }
              ctx.stroke();
              if (open) {
                ctx.beginPath();
                ctx.moveTo(x, top);
                ctx.lineTo(x - cap, top + 2 * cap);
                ctx.lineTo(x + cap, top + 2 * cap);
                ctx.closePath();
                ctx.fill();
              }
            }
          }
          ctx.restore();
        },
      ],
    },
  };
}

// Draws (or updates) a uPlot chart in container. make(width) returns the options; data is
// uPlot's aligned table; key names the chart's structure: the same key updates the data in
// place (keeping the zoom unless the data's extent changed), another rebuilds the chart.
export function drawPlot(container, key, make, data, height = 300) {
  const width = Math.max(280, container.clientWidth || 600);
  const prev = container._plot;
  if (prev && prev.key === key && prev.json === JSON.stringify(data)) return prev.u;
  if (prev) prev.u.destroy();
  container.replaceChildren();
  const u = new uPlot({ ...make(width), width, height }, data, container);
  container._plot = { key, u, json: JSON.stringify(data) };
  if (!container._ro && typeof ResizeObserver !== 'undefined') {
    let last = width;
    container._ro = new ResizeObserver(() => {
      const w = Math.max(280, container.clientWidth || 600);
      if (container._plot && Math.abs(w - last) > 4) {
        last = w;
        container._plot.u.setSize({ width: w, height });
      }
    });
    container._ro.observe(container);
  }
  return u;
}

export function destroyPlot(container) {
  if (container._plot) container._plot.u.destroy();
  container._plot = null;
  if (container._ro) container._ro.disconnect();
  container._ro = null;
}

const scatter = (label, colour, extra = {}) => ({
  label,
  stroke: colour,
  fill: colour,
  width: 0,
  paths: () => null,
  points: { show: true, size: 8, stroke: colour, fill: colour, width: 1 },
  ...extra,
});

const line = (label, colour, extra = {}) => ({
  label,
  stroke: colour,
  width: 2,
  spanGaps: true,
  points: { show: false },
  ...extra,
});

// Aligns scattered points and smooth curves on one sorted x array (nulls elsewhere).
function align(xsets) {
  const xs = [...new Set(xsets.flat().filter(isNum))].sort((a, b) => a - b);
  const index = new Map(xs.map((x, i) => [x, i]));
  return { xs, at: (x) => index.get(x) };
}

// Phase boundary of one section: F_ex at each point against the varied parameter, with the
// estimate's interval [lo, hi] as a bar, and the section's fitted line.
//   sec = { varied, xLabel, points: [{x, F_ex, lo, hi}], line: [{x, y}] | null, lineLabel }
export function phasePlot(container, sec) {
  const pts = sec.points.filter((p) => isNum(p.x));
  const curve = (sec.line || []).filter((p) => isNum(p.x) && isNum(p.y));
  const { xs, at } = align([pts.map((p) => p.x), curve.map((p) => p.x)]);
  const F = xs.map(() => null), lo = xs.map(() => null), hi = xs.map(() => null), fit = xs.map(() => null);
  for (const p of pts) {
    const i = at(p.x);
    F[i] = isNum(p.F_ex) ? p.F_ex : null;
    lo[i] = isNum(p.lo) ? p.lo : null;
    hi[i] = isNum(p.hi) ? p.hi : p.hi === Infinity ? Infinity : null;
  }
  for (const p of curve) fit[at(p.x)] = p.y;
  const xr = padRange(xs, false);
  const yr = padRange([...F, ...lo, ...hi.filter(isNum), ...fit], false, true);
  const series = [{ label: sec.xLabel }, scatter('F_ex', COLOURS.data)];
  const data = [xs, F];
  if (curve.length) {
    series.push(line(sec.lineLabel || 'fit', COLOURS.fit, { dash: [6, 4] }));
    data.push(fit);
  }
  return drawPlot(
    container,
    `phase:${sec.xLabel}:${curve.length > 0}`,
    () => ({
      scales: { x: { time: false, range: () => xr }, y: { range: () => yr } },
      axes: [axis(sec.xLabel, { values: linValues }), axis('F_ex  [m g]', { values: linValues, size: 60 })],
      series,
      legend: { show: true },
      plugins: [errorBars([{ series: 1, lo, hi, colour: COLOURS.data }])],
    }),
    data,
    280,
  );
}

// The master collapse: measured F_ex L against the master model's prediction, one colour
// per section, the diagonal, and the measurement's interval (lo L, hi L) as bars.
//   groups = [{ label, points: [{pred, meas, lo, hi}] }]
export function collapsePlot(container, groups) {
  const all = groups.flatMap((g) => g.points).filter((p) => isNum(p.pred));
  const { xs, at } = align([all.map((p) => p.pred)]);
  const r = padRange([...all.map((p) => p.pred), ...all.map((p) => p.meas)], false);
  // The measured axis also holds the bars (open ones are drawn to the edge).
  const ry = padRange([r[0], r[1], ...all.map((p) => p.lo), ...all.map((p) => p.hi).filter(isNum)], false);
  const series = [{ label: 'master model F_ex L' }];
  const data = [xs];
  const bars = [];
  groups.forEach((g, k) => {
    const colour = PALETTE[k % PALETTE.length];
    const y = xs.map(() => null), lo = xs.map(() => null), hi = xs.map(() => null);
    for (const p of g.points) {
      if (!isNum(p.pred)) continue;
      const i = at(p.pred);
      y[i] = isNum(p.meas) ? p.meas : null;
      lo[i] = isNum(p.lo) ? p.lo : null;
      hi[i] = isNum(p.hi) ? p.hi : p.hi === Infinity ? Infinity : null;
    }
    series.push(scatter(g.label, colour));
    data.push(y);
    bars.push({ series: series.length - 1, lo, hi, colour });
  });
  // The diagonal, measured = predicted, over the whole range.
  const dx = [...new Set([...xs, r[0], r[1]])].sort((a, b) => a - b);
  const remap = (arr) => dx.map((x) => (at(x) === undefined ? null : arr[at(x)]));
  const data2 = [dx, ...data.slice(1).map(remap), dx.slice()];
  for (const b of bars) {
    b.lo = remap(b.lo);
    b.hi = remap(b.hi);
  }
  series.push(line('measured = predicted', COLOURS.diagonal, { width: 1.5, dash: [4, 4] }));
  return drawPlot(
    container,
    `collapse:${groups.map((g) => g.label).join('|')}`,
    () => ({
      scales: { x: { time: false, range: () => r }, y: { range: () => ry } },
      axes: [
        axis('master model prediction of F_ex L  [m g d]', { values: linValues }),
        axis('measured F_ex L  [m g d]', { values: linValues, size: 60 }),
      ],
      series,
      plugins: [errorBars(bars)],
    }),
    data2,
    380,
  );
}

// Finite size of one section of L: F_ex L against 1/L at the points (their interval as bars),
// the chosen fit and its 95% band (shaded between its bounds).
//   fs = { points: [{x, y, lo, hi}], curve: [{x, y, lo, hi}], formula }
export function finiteSizePlot(container, fs) {
  const pts = fs.points.filter((p) => isNum(p.x));
  const curve = fs.curve.filter((p) => isNum(p.x) && isNum(p.y));
  const { xs, at } = align([pts.map((p) => p.x), curve.map((p) => p.x)]);
  const y = xs.map(() => null), lo = xs.map(() => null), hi = xs.map(() => null);
  const fit = xs.map(() => null), bandLo = xs.map(() => null), bandHi = xs.map(() => null);
  for (const p of pts) {
    const i = at(p.x);
    y[i] = isNum(p.y) ? p.y : null;
    lo[i] = isNum(p.lo) ? p.lo : null;
    hi[i] = isNum(p.hi) ? p.hi : null;
  }
  for (const p of curve) {
    const i = at(p.x);
    fit[i] = p.y;
    bandLo[i] = p.lo;
    bandHi[i] = p.hi;
  }
  const hasBand = bandLo.some(isNum);
  const xr = [0, (xs.length ? Math.max(...xs) : 0.1) * 1.08 || 0.1];
  const yr = padRange([...y, ...lo, ...hi, ...fit, ...bandLo, ...bandHi], false);
  const series = [{ label: '1/L' }, scatter('F_ex L', COLOURS.data), line(`fit ${fs.formula || ''}`, COLOURS.fit)];
  const data = [xs, y, fit];
  const bands = [];
  if (hasBand) {
    const faint = { width: 1, stroke: 'rgba(42,157,92,0.45)' };
    series.push(line('95 % band (upper)', COLOURS.fit, faint), line('95 % band (lower)', COLOURS.fit, faint));
    data.push(bandHi, bandLo);
    bands.push({ series: [3, 4], fill: 'rgba(42,157,92,0.15)' });
  }
  return drawPlot(
    container,
    `finite:${hasBand}`,
    () => ({
      scales: { x: { time: false, range: () => xr }, y: { range: () => yr } },
      axes: [axis('1/L  [1/d]', { values: linValues }), axis('F_ex L  [m g d]', { values: linValues, size: 60 })],
      series,
      bands,
      legend: { show: true },
      plugins: [errorBars([{ series: 1, lo, hi, colour: COLOURS.data }])],
    }),
    data,
    300,
  );
}

// E_y(t) of one or more runs on a log scale, coloured by outcome; dashed beside it E_y*(t)
// and dotted c1(t) on a linear axis at the right, for the runs whose series have them.
//   runs = [{ id, F, outcome, series: {t: [], E_y: [], E_y_star?: [], c1?: []}, t_decided }]
export function tracePlot(container, runs) {
  const traces = traceOf(runs);
  const tables = traces.map((r) => [r.t, r.E_y, ...(r.E_y_star ? [r.E_y_star] : []), ...(r.c1 ? [r.c1] : [])]);
  const data = tables.length ? uPlot.join(tables) : [[], []];
  const series = [{ label: 't' }];
  const eySeries = []; // index in series of each run's E_y, for the decision marks
  const width = traces.length > 6 ? 1.25 : 1.75;
  const value = (u, v) => (v == null ? '–' : num(v, 3));
  traces.forEach((r) => {
    const colour = COLOURS[r.outcome] || COLOURS.undecided;
    eySeries.push(series.length);
    series.push(line(`run ${r.id}: F = ${num(r.F, 4)}, ${r.outcome || r.status || '?'}`, colour, { width, value }));
    if (r.E_y_star) series.push(line(`run ${r.id}: E_y*`, colour, { width, value, dash: [6, 3] }));
    if (r.c1) series.push(line(`run ${r.id}: c1`, colour, { width, value, dash: [1, 3], scale: 'c1' }));
  });
  if (!traces.length) series.push(line('no series', COLOURS.undecided));
  const withC1 = traces.some((r) => r.c1);
  const axes = [axis('t  [√(d/g)]', { values: linValues }), axis('E_y  [m g d]', { values: logValues, size: 64 })];
  if (withC1) axes.push(axis('c1  [√(g d)]', { scale: 'c1', side: 1, values: linValues, size: 60, grid: { show: false } }));
  const decided = traces.map((r) => r.t_decided);
  const colours = traces.map((r) => COLOURS[r.outcome] || COLOURS.undecided);
  const columns = (r) => `${r.E_y_star ? '*' : ''}${r.c1 ? 'c' : ''}`;
  return drawPlot(
    container,
    `trace:${traces.map((r) => `${r.id}:${r.outcome}${columns(r)}`).join(',')}`,
    () => ({
      scales: { x: { time: false }, y: { distr: 3, log: 10 }, ...(withC1 ? { c1: { auto: true } } : {}) },
      axes,
      series,
      plugins: [decisionMarks(decided, colours, eySeries)],
    }),
    data,
    320,
  );
}

// Colour of the k-th of n amplitudes, from the arrested red (the lowest F) to the flowing blue.
function rampColour(k, n) {
  const a = [0xc8, 0x32, 0x2d], b = [0x1f, 0x6f, 0xb4];
  const f = n > 1 ? k / (n - 1) : 1;
  return `#${a.map((v, i) => Math.round(v + (b[i] - v) * f).toString(16).padStart(2, '0')).join('')}`;
}

// The survival plot of a point: fraction of runs not yet called arrested against t, a step line
// per amplitude (curves from model.js survivalOf), '+' where an undecided run left the count
// (censored), dashed verticals at the observation times T; the legend gives S and the runs at
// risk at the cursor.
export function survivalPlot(container, curves, horizons = []) {
  const xs = [...new Set(curves.flatMap((c) => c.t))].sort((a, b) => a - b);
  const series = [{ label: 't' }];
  const data = [xs];
  const colours = curves.map((c, k) => rampColour(k, curves.length));
  const risk = [null];
  curves.forEach((c, k) => {
    const at = xs.map((x) => survivalAt(c, x));
    data.push(at.map((v) => (v ? v.S : null)));
    risk.push(at.map((v) => (v ? v.at_risk : null)));
    series.push(
      line(`F = ${num(c.F, 5)} (${c.runs ?? '?'} run${c.runs === 1 ? '' : 's'})`, colours[k], {
        width: c.near ? 3 : 1.5,
        spanGaps: false,
        paths: uPlot.paths.stepped({ align: 1 }),
        value: (u, v, si, di) => (v == null ? '–' : `${num(v, 3)}${isNum(risk[si]?.[di]) ? `, ${risk[si][di]} at risk` : ''}`),
      }),
    );
  });
  if (!curves.length) {
    series.push(line('no runs', COLOURS.undecided));
    data.push(xs.map(() => null));
  }
  // The axis ends where the runs were watched to: a longer horizon none reached is not drawn.
  const tEnd = Math.max(1, ...xs);
  const Ts = horizons.filter((T) => isNum(T) && T <= tEnd * (1 + 1e-9));
  const xr = [0, tEnd * 1.02];
  return drawPlot(
    container,
    `survival:${curves.map((c) => `${c.F}:${c.near}`).join(',')}`,
    () => ({
      scales: { x: { time: false, range: () => xr }, y: { range: () => [-0.02, 1.05] } },
      axes: [axis('t  [√(d/g)]', { values: linValues }), axis('fraction not yet arrested', { values: linValues, size: 56 })],
      series,
      plugins: [censorMarks(curves, colours, Ts)],
    }),
    data,
    300,
  );
}

// '+' at each censoring of the survival curves, and a dashed vertical at each horizon T.
function censorMarks(curves, colours, horizons) {
  return {
    hooks: {
      draw: [
        (u) => {
          const ctx = u.ctx;
          const px = uPlot.pxRatio;
          const { left, top, width, height } = u.bbox;
          ctx.save();
          ctx.beginPath();
          ctx.rect(left, top, width, height);
          ctx.clip();
          ctx.strokeStyle = COLOURS.diagonal;
          ctx.lineWidth = 1 * px;
          ctx.setLineDash([4 * px, 4 * px]);
          for (const T of horizons) {
            const x = u.valToPos(T, 'x', true);
            ctx.beginPath();
            ctx.moveTo(x, top);
            ctx.lineTo(x, top + height);
            ctx.stroke();
          }
          ctx.setLineDash([]);
          ctx.lineWidth = 1.5 * px;
          const arm = 4 * px;
          curves.forEach((c, k) => {
            if (!u.series[k + 1]?.show) return;
            ctx.strokeStyle = colours[k];
            for (const m of c.censored) {
              const x = u.valToPos(m.t, 'x', true), y = u.valToPos(m.S, 'y', true);
              ctx.beginPath();
              ctx.moveTo(x - arm, y);
              ctx.lineTo(x + arm, y);
              ctx.moveTo(x, y - arm);
              ctx.lineTo(x, y + arm);
              ctx.stroke();
            }
          });
          ctx.restore();
        },
      ],
    },
  };
}

// Small triangles on the time axis where each run was decided.
function decisionMarks(times, colours, seriesIndex) {
  return {
    hooks: {
      draw: [
        (u) => {
          const ctx = u.ctx;
          const px = uPlot.pxRatio;
          const { top, height } = u.bbox;
          times.forEach((t, k) => {
            const s = u.series[seriesIndex[k]];
            if (t == null || !s || !s.show) return;
            const x = u.valToPos(t, 'x', true);
            ctx.save();
            ctx.fillStyle = colours[k];
            ctx.beginPath();
            ctx.moveTo(x, top + height);
            ctx.lineTo(x - 4 * px, top + height - 8 * px);
            ctx.lineTo(x + 4 * px, top + height - 8 * px);
            ctx.closePath();
            ctx.fill();
            ctx.restore();
          });
        },
      ],
    },
  };
}
