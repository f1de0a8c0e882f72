// The runs of the chosen point as a table with a tick box per run, and the E_y(t) traces of
// the ticked runs.
import { h, fill, num, duration, statusBadge, isNum } from '../util.js';
import { pointLabel } from '../model.js';
import { tracePlot, COLOURS } from '../plots.js';

// chosen: the live set of chosen run ids (read again when a row is clicked).
function runRow(r, chosen, onToggle) {
  const rid = String(r.id);
  const box = h('input', {
    type: 'checkbox',
    class: 'run-pick',
    checked: chosen.has(rid),
    'aria-label': `draw run ${rid}`,
    onclick: (ev) => {
      ev.stopPropagation();
      onToggle(rid, ev.target.checked);
    },
  });
  return h(
    'tr',
    { class: `clickable${chosen.has(rid) ? ' selected' : ''}`, 'data-run': rid, onclick: () => onToggle(rid, !chosen.has(rid)) },
    h('td', null, box),
    h('td', { class: 'num' }, rid),
    h('td', { class: 'num' }, isNum(r.round) && r.round >= 0 ? String(r.round) : '–'),
    h('td', { class: 'num' }, num(r.F, 5)),
    h('td', null, statusBadge(r.status)),
    h('td', null, r.outcome ? statusBadge(r.outcome) : '–'),
    h('td', { class: 'num' }, isNum(r.t_decided) && r.t_decided > 0 ? num(r.t_decided, 4) : '–'),
    h('td', { class: 'num' }, isNum(r.t_end) && r.t_end > 0 ? num(r.t_end, 4) : '–'),
    h('td', { class: 'num' }, duration(r.cpu_s)),
    h('td', { class: 'note run-verdict', title: r.verdict || '' }, h('div', null, r.verdict || r.stop_reason || '')),
  );
}

export function runsPanel(onToggle) {
  const title = h('h2', null, 'Runs');
  const body = h('tbody');
  const traceBox = h('div', { class: 'plot', id: 'trace-plot' });
  const traceNote = h('p', { class: 'note' }, 'Choose a point above to see its runs.');
  const head = h(
    'tr',
    null,
    h('th', { title: 'draw its E_y(t)' }, '', ''),
    h('th', { class: 'num' }, 'run'),
    h('th', { class: 'num' }, 'round'),
    h('th', { class: 'num' }, 'F [m g]'),
    h('th', null, 'status'),
    h('th', null, 'outcome'),
    h('th', { class: 'num' }, 't decided'),
    h('th', { class: 'num' }, 't end'),
    h('th', { class: 'num' }, 'CPU'),
    h('th', null, 'verdict'),
  );
  const legend = h(
    'div',
    { class: 'caption' },
    h('span', { class: 'legend-key' }, h('i', { style: { background: COLOURS.flowing } }), 'flowing'),
    h('span', { class: 'legend-key' }, h('i', { style: { background: COLOURS.arrested } }), 'arrested'),
    h('span', { class: 'legend-key' }, h('i', { style: { background: COLOURS.undecided } }), 'undecided / not finished'),
    '▲ on the time axis: when the run was decided',
  );
  return {
    element: h(
      'div',
      { class: 'card', id: 'point-card' },
      title,
      h('table', { class: 'grid runs', id: 'runs' }, h('thead', null, head), body),
      h('div', { class: 'plot-card' }, legend, traceBox),
      traceNote,
    ),
    // The runs of point pt (none chosen: an empty table and plot).
    render(pt, runs, chosen) {
      if (!pt) {
        title.textContent = 'Runs';
        fill(body);
        traceNote.textContent = 'Choose a point above to see its runs.';
        tracePlot(traceBox, []);
        return;
      }
      title.textContent = `Runs of point ${pt.idx ?? ''} (${pointLabel(pt)})`;
      fill(body, ...runs.map((r) => runRow(r, chosen, onToggle)));
    },
    // The traces of the runs drawn, out of `wanted` chosen.
    drawTraces(drawn, wanted) {
      traceNote.textContent = wanted
        ? drawn.length < wanted
          ? `${wanted - drawn.length} of the chosen runs have no E_y(t) yet.`
          : ''
        : 'Tick runs in the table to draw their E_y(t).';
      tracePlot(traceBox, drawn);
    },
  };
}
