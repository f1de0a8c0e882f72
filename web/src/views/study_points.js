// The points of a study as a table; clicking a row chooses that point.
import { h, fill, num, duration, statusBadge, isNum } from '../util.js';
import { ceilingMarkOf } from '../ceiling.js';

function ceilingMark(pt) {
  const m = ceilingMarkOf(pt.ceiling);
  return m ? h('span', { class: m.cls, title: m.title }, ' ', m.text) : null;
}

function pointRow(pt, selected, onChoose) {
  const tr = h(
    'tr',
    { class: `clickable${selected ? ' selected' : ''}`, 'data-point': pt.id, onclick: () => onChoose(pt.id) },
    h('td', { class: 'num' }, String(pt.idx ?? '')),
    ['L', 'h', 'E_cb', 's_cb'].map((k) => h('td', { class: 'num' }, num(pt[k], 4))),
    h('td', { class: 'num' }, isNum(pt.N) ? String(pt.N) : '–'),
    h('td', null, statusBadge(pt.status), pt.bracketed === false && pt.status === 'running' ? h('span', { class: 'note' }, ' bracketing') : null, ceilingMark(pt)),
    h('td', { class: 'num' }, num(pt.F_ex, 4)),
    h('td', { class: 'num' }, isNum(pt.lo) || isNum(pt.hi) ? `[${num(pt.lo, 3)}, ${isNum(pt.hi) ? num(pt.hi, 3) : '∞'})` : '–'),
    h('td', { class: 'num' }, isNum(pt.w_rel) ? `${num(100 * pt.w_rel, 2)} %` : '–'),
    h('td', { class: 'num' }, `${pt.runs ?? 0}${pt.undecided ? ` (${pt.undecided} undecided)` : ''}`),
    h('td', { class: 'num' }, duration(pt.cpu_s)),
  );
  if (pt.message) tr.title = pt.message;
  return tr;
}

export function pointsTable(onChoose) {
  const body = h('tbody');
  const head = h(
    'tr',
    null,
    ['#', 'L', 'h', 'E_cb', 's_cb', 'N'].map((k) => h('th', { class: 'num' }, k)),
    h('th', null, 'status'),
    h('th', { class: 'num' }, 'F_ex [m g]'),
    h('th', { class: 'num' }, 'interval'),
    h('th', { class: 'num', title: 'relative width of the interval' }, 'w/F_ex'),
    h('th', { class: 'num' }, 'runs'),
    h('th', { class: 'num' }, 'CPU'),
  );
  return {
    element: h('div', { class: 'card' }, h('h2', null, 'Points'), h('table', { class: 'grid points', id: 'points' }, h('thead', null, head), body)),
    render(points, selectedId) {
      fill(body, ...points.map((pt) => pointRow(pt, String(pt.id) === String(selectedId), onChoose)));
    },
  };
}
