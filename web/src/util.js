// Small DOM and formatting helpers.

// h('div', {class: 'x', onclick: fn}, 'text', child, [more]) -> element
export function h(tag, attrs, ...children) {
  const el = document.createElement(tag);
  if (attrs) {
    for (const [k, v] of Object.entries(attrs)) {
      if (v === undefined || v === null || v === false) continue;
      if (k.startsWith('on') && typeof v === 'function') el.addEventListener(k.slice(2), v);
      else if (k === 'class') el.className = v;
      else if (k === 'style' && typeof v === 'object') Object.assign(el.style, v);
      else if (k in el && typeof v !== 'string') el[k] = v;
      else el.setAttribute(k, v === true ? '' : String(v));
    }
  }
  append(el, children);
  return el;
}

function append(el, children) {
  for (const c of children) {
    if (c === undefined || c === null || c === false) continue;
    if (Array.isArray(c)) append(el, c);
    else el.append(c instanceof Node ? c : document.createTextNode(String(c)));
  }
}

// Replaces el's children (arrays are flattened; null, undefined and false are skipped).
export function fill(el, ...children) {
  el.replaceChildren();
  append(el, children);
  return el;
}

export const isNum = (x) => typeof x === 'number' && Number.isFinite(x);

// A number with `digits` significant digits, no trailing noise; '–' for unknown.
export function num(x, digits = 4) {
  if (x === Infinity) return '∞';
  if (!isNum(x)) return '–';
  if (x === 0) return '0';
  const a = Math.abs(x);
  if (a >= 1e6 || a < 1e-4) return x.toExponential(Math.max(0, digits - 1)).replace('e+', 'e');
  return String(Number(x.toPrecision(digits)));
}

// A value with its error, the error to 2 significant digits and the value to match.
export function withErr(v, err) {
  if (!isNum(v)) return '–';
  if (!isNum(err) || err <= 0) return num(v);
  const e = Number(err.toPrecision(2));
  const decimals = Math.max(0, 1 - Math.floor(Math.log10(e)));
  if (decimals > 8 || Math.abs(v) >= 1e6) return `${num(v)} ± ${num(err, 2)}`;
  return `${v.toFixed(decimals)} ± ${e.toFixed(decimals)}`;
}

// Seconds as "42 s", "7.5 min", "3 h 20 min", "2 d 4 h".
export function duration(s) {
  if (!isNum(s) || s < 0) return '–';
  if (s < 10) return `${s.toFixed(1)} s`;
  if (s < 90) return `${Math.round(s)} s`;
  if (s < 3600) return `${(s / 60).toFixed(s < 600 ? 1 : 0)} min`;
  if (s < 86400) {
    const hr = Math.floor(s / 3600);
    return `${hr} h ${Math.round((s - 3600 * hr) / 60)} min`;
  }
  const d = Math.floor(s / 86400);
  return `${d} d ${Math.round((s - 86400 * d) / 3600)} h`;
}

// Unix seconds as a local date and time, "2026-12-13 10:56".
export function when(t) {
  if (!isNum(t) || t <= 0) return '–';
  const d = new Date(t * 1000);
  const p = (n) => String(n).padStart(2, '0');
  return `${d.getFullYear()}-${p(d.getMonth() + 1)}-${p(d.getDate())} ${p(d.getHours())}:${p(d.getMinutes())}`;
}

export function statusBadge(status) {
  return h('span', { class: `badge st-${String(status || 'unknown').replace(/[^a-z_]/gi, '')}` }, status || '?');
}

// A progress bar: done (and failed) out of total, with the text beside it.
export function progressBar(done, total, failed = 0, running = 0) {
  const pct = (n) => (total > 0 ? `${(100 * Math.min(n, total)) / total}%` : '0%');
  return h(
    'div',
    { class: 'progress', title: `${done} done, ${failed} failed, ${running} running of ${total}` },
    h('div', { class: 'bar' },
      h('span', { class: 'done', style: { width: pct(done) } }),
      h('span', { class: 'failed', style: { width: pct(failed) } }),
      h('span', { class: 'running', style: { width: pct(running) } })),
    h('span', { class: 'ptext' }, `${done}${failed ? ` + ${failed} failed` : ''} / ${total}`),
  );
}

export const FINAL_STUDY = new Set(['complete', 'failed', 'canceled']);
export const FINAL_RUN = new Set(['done', 'failed', 'canceled']);
