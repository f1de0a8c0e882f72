// The runs of the chosen point as a table with a tick box per run, F_ex against observation
// time with the survival plot beside it, and the E_y(t) traces of the ticked runs.
import { h, fill, num, duration, statusBadge, isNum } from '../util.js';
import { pointLabel, survivalOf, driftText, doublingsText, priorText } from '../model.js';
import { tracePlot, survivalPlot, COLOURS } from '../plots.js';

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

// A step and its 95% interval ("1.234 [1.2, 1.27]"), or a dash while it is not seen.
function stepText(v, lo, hi) {
  return isNum(v) ? `${num(v, 4)} [${isNum(lo) ? num(lo, 4) : '–'}, ${isNum(hi) ? num(hi, 4) : '∞'}]` : '–';
}

// F_ex against observation time (the point's observation_time): one row per horizon T, with the
// bracket [F_arr(T), F_flow(T)] beside the verdicts' F_ex(T).
function horizonRows(obs) {
  const hs = Array.isArray(obs?.horizons) ? obs.horizons : [];
  return hs.map((x) =>
    h(
      'tr',
      null,
      h('td', { class: 'num' }, num(x.T, 5)),
      h('td', { class: 'num f-arr' }, stepText(x.F_arr, x.F_arr_lo, x.F_arr_hi)),
      h('td', { class: 'num f-flow' }, stepText(x.F_flow, x.F_flow_lo, x.F_flow_hi)),
      h('td', { class: 'num' }, isNum(x.F_ex) ? num(x.F_ex, 4) : '–'),
      h('td', { class: 'num' }, isNum(x.lo) ? `[${num(x.lo, 4)}, ${isNum(x.hi) ? num(x.hi, 4) : '∞'}]` : '–'),
      h('td', { class: 'num' }, String(x.flowing)),
      h('td', { class: 'num' }, String(x.arrested)),
      h('td', { class: 'num' }, String(x.undecided)),
      h('td', { class: 'num' }, String(x.censored)),
    ),
  );
}

export function runsPanel(onToggle) {
  const title = h('h2', null, 'Runs');
  const body = h('tbody');
  const traceBox = h('div', { class: 'plot', id: 'trace-plot' });
  const traceNote = h('p', { class: 'note' }, 'Choose a point above to see its runs.');
  const horizonBody = h('tbody');
  const horizonNote = h('p', { class: 'note' });
  const priorNote = h('p', { class: 'note', id: 'location-prior' });
  const survivalBox = h('div', { class: 'plot', id: 'survival-plot' });
  const survivalCaption = h('div', { class: 'caption' });
  const survivalCard = h('div', { class: 'plot-card survival' }, survivalBox, survivalCaption);
  const horizonTable = h(
    'table',
    { class: 'grid horizons', id: 'horizons' },
    h(
      'thead',
      null,
      h(
        'tr',
        null,
        h('th', { class: 'num', title: 'observation time' }, 'T'),
        h('th', { class: 'num', title: 'the step of "called arrested by T", 95% interval' }, 'F_arr(T)'),
        h('th', { class: 'num', title: 'the step of "called flowing by T", 95% interval' }, 'F_flow(T)'),
        h('th', { class: 'num', title: 'from the verdicts at T' }, 'F_ex(T)'),
        h('th', { class: 'num' }, '95% interval'),
        h('th', { class: 'num' }, 'flowing'),
        h('th', { class: 'num' }, 'arrested'),
        h('th', { class: 'num' }, 'undecided'),
        h('th', { class: 'num', title: 'watched less than T without a verdict: left out' }, 'censored'),
      ),
    ),
    horizonBody,
  );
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
      horizonNote,
      priorNote,
      h('div', { class: 'horizon-row' }, horizonTable, survivalCard),
      h('div', { class: 'plot-card' }, legend, traceBox),
      traceNote,
    ),
    // The runs of point pt (none chosen: an empty table and plot); observation and prior: the
    // point detail's observation_time and location_prior.
    render(pt, runs, chosen, observation, prior) {
      priorNote.textContent = priorText(prior, pt);
      priorNote.hidden = !priorNote.textContent;
      fill(horizonBody, ...horizonRows(observation));
      horizonTable.hidden = !observation;
      survivalCard.hidden = !observation;
      if (observation) {
        const curves = survivalOf(observation, pt?.F_ex);
        const all = Array.isArray(observation.survival) ? observation.survival.length : 0;
        survivalCaption.textContent =
          `Runs not yet called arrested against t (Kaplan-Meier), a line per amplitude` +
          `${all > curves.length ? ` (the ${curves.length} of ${all} nearest F_ex)` : ''}, thick within 2% of F_ex; ` +
          `+ where an undecided run left the count; dashed: the observation times T.`;
        survivalPlot(survivalBox, curves, (observation.horizons || []).map((x) => x.T));
      }
      const measures = observation?.observable === 'arrest_by_horizon'
        ? `This point measures F_arr(T = ${num(observation.horizon ?? observation.t_max, 5)}), arrested by the horizon${
          doublingsText(observation) ? ` (${doublingsText(observation)})` : ''}${
          observation.converged === true ? `: converged (F_arr(2T) drifts ${driftText(observation)})`
            : observation.converged === false ? `: NOT converged (F_arr(2T) drifts ${driftText(observation)})` : ''}. `
        : observation ? 'This point measures F_ex from the verdicts. ' : '';
      horizonNote.textContent = observation
        ? `${measures}F_arr(T) and F_flow(T), the steps of "called arrested by T" and "called flowing by T", bracket F_ex ` +
          `(t_max ${num(observation.t_max, 5)}, runs continued up to ${num(observation.t_max_long, 5)}: ` +
          `${observation.continued}); a run without a verdict whose horizon ended before T is censored.`
        : '';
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
