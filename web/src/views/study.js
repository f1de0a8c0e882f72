// One study: progress, the fitted constants and the consistency verdict, the phase boundary
// of each section, the master collapse, the points, and per point its runs and the E_y(t)
// traces of the chosen runs.
import { api, ApiError, workers } from '../api.js';
import { h, fill, num, duration, when, statusBadge, progressBar, isNum, withErr, FINAL_STUDY, FINAL_RUN } from '../util.js';
import { progressOf, pointsOf, runsOf, fitOf, pointLabel, time } from '../model.js';
import { phasePlot, collapsePlot, tracePlot, destroyPlot, COLOURS } from '../plots.js';
import { remainingText } from './list.js';

const MAX_TRACES = 12;

export function studyView(root, id, query) {
  const state = {
    study: null,
    points: [],
    fitStamp: null,
    pointId: query.get('point') || null,
    chosen: new Set((query.get('runs') || '').split(',').filter(Boolean)),
    runs: [],
    series: new Map(), // run id -> run with series (finished runs are cached for good)
    destroyed: false,
    workers: 0,
  };
  workers().then((n) => (state.workers = n));

  const title = h('h1', null, `Study #${id}`);
  const cancelBtn = h('button', { class: 'button danger', id: 'cancel', hidden: true, onclick: onCancel }, 'Cancel study');
  const message = h('div', { class: 'error-box', hidden: true });
  const stats = h('div', { class: 'stats' });
  const fitBox = h('div', { id: 'fit' }, h('p', { class: 'note' }, 'No fit yet.'));
  const sectionsBox = h('div', { class: 'plots', id: 'sections' });
  const sectionsNote = h('p', { class: 'note' });
  const collapseBox = h('div', { class: 'plot', id: 'collapse-plot' });
  const collapseNote = h('p', { class: 'note' });
  const pointsBody = h('tbody');
  const pointTitle = h('h2', null, 'Runs');
  const runsBody = h('tbody');
  const traceBox = h('div', { class: 'plot', id: 'trace-plot' });
  const traceNote = h('p', { class: 'note' }, 'Choose a point above to see its runs.');

  root.append(
    h('div', { class: 'head' }, title, cancelBtn),
    message,
    h('div', { class: 'card' }, stats),
    h('div', { class: 'card' }, h('h2', null, 'Fitted constants'), fitBox),
    h('div', { class: 'card' }, h('h2', null, 'Phase boundary by section'), sectionsNote, sectionsBox),
    h(
      'div',
      { class: 'card' },
      h('h2', null, 'Master collapse'),
      h('p', { class: 'note' }, 'Measured F_ex L against the master model F_ex L = (1 + χ h / s_cb) ã E_cb + b̃ h; the bars are the estimate\u2019s interval. On the dashed diagonal the model holds.'),
      collapseNote,
      h('div', { class: 'plot-card' }, collapseBox),
    ),
    h(
      'div',
      { class: 'card' },
      h('h2', null, 'Points'),
      h(
        'table',
        { class: 'grid points', id: 'points' },
        h(
          'thead',
          null,
          h(
            'tr',
            null,
            ['#', 'L', 'h', 'E_cb', 's_cb', 'N'].map((k) => h('th', { class: 'num' }, k)),
            h('th', null, 'status'),
            h('th', { class: 'num' }, 'F_ex [m g]'),
            h('th', { class: 'num' }, 'interval'),
            h('th', { class: 'num', title: 'relative width of the interval' }, 'w/F_ex'),
            h('th', { class: 'num' }, 'runs'),
            h('th', { class: 'num' }, 'CPU'),
          ),
        ),
        pointsBody,
      ),
    ),
    h(
      'div',
      { class: 'card', id: 'point-card' },
      pointTitle,
      h(
        'table',
        { class: 'grid runs', id: 'runs' },
        h(
          'thead',
          null,
          h(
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
          ),
        ),
        runsBody,
      ),
      h(
        'div',
        { class: 'plot-card' },
        h(
          'div',
          { class: 'caption' },
          h('span', { class: 'legend-key' }, h('i', { style: { background: COLOURS.flowing } }), 'flowing'),
          h('span', { class: 'legend-key' }, h('i', { style: { background: COLOURS.arrested } }), 'arrested'),
          h('span', { class: 'legend-key' }, h('i', { style: { background: COLOURS.undecided } }), 'undecided / not finished'),
          '▲ on the time axis: when the run was decided',
        ),
        traceBox,
      ),
      traceNote,
    ),
  );

  async function onCancel() {
    if (!confirm(`Cancel study #${id}? Its unfinished points stop; finished runs are kept.`)) return;
    cancelBtn.disabled = true;
    try {
      await api.cancel(id);
      await refresh();
    } catch (err) {
      showMessage(`Cancel failed: ${err.message}`);
    } finally {
      cancelBtn.disabled = false;
    }
  }

  function showMessage(text) {
    message.hidden = !text;
    message.textContent = text || '';
  }

  function setQuery() {
    const q = new URLSearchParams();
    if (state.pointId) q.set('point', state.pointId);
    if (state.chosen.size) q.set('runs', [...state.chosen].join(','));
    const hash = `#/study/${id}${q.toString() ? `?${q}` : ''}`;
    if (location.hash !== hash) history.replaceState(null, '', hash);
  }

  function renderHeader(s) {
    const p = progressOf(s);
    fill(title, `Study #${s.id ?? id}: ${s.name || '(unnamed)'} `, statusBadge(s.status));
    cancelBtn.hidden = FINAL_STUDY.has(s.status);
    showMessage(s.message && s.status !== 'complete' ? s.message : '');
    const stat = (k, v, t) => h('div', { class: 'stat', title: t || '' }, h('div', { class: 'k' }, k), h('div', { class: 'v' }, v));
    fill(stats,
      h('div', { class: 'stat', style: { gridColumn: 'span 2' } }, h('div', { class: 'k' }, 'points done / total'),
        progressBar(p.points_done, p.points_total, p.points_failed, p.points_running)),
      stat('runs done / running / queued', `${p.runs_done} / ${p.runs_running} / ${p.runs_queued}${p.runs_failed ? `, ${p.runs_failed} failed` : ''}`),
      stat('CPU time', duration(p.cpu_s), 'CPU time of the finished runs'),
      stat('estimated remaining', remainingText(s, p, state.workers)),
      stat('submitted', when(time(s, 'created'))),
      stat(FINAL_STUDY.has(s.status) ? 'finished' : 'updated', when(FINAL_STUDY.has(s.status) ? time(s, 'finished') ?? time(s, 'updated') : time(s, 'updated'))),
    );
    if (s.description) stats.append(h('div', { class: 'stat', style: { gridColumn: '1 / -1' } }, h('div', { class: 'note' }, s.description)));
  }

  function renderPoints() {
    fill(pointsBody,
      ...state.points.map((pt) => {
        const tr = h(
          'tr',
          {
            class: `clickable${String(pt.id) === String(state.pointId) ? ' selected' : ''}`,
            'data-point': pt.id,
            onclick: () => choosePoint(pt.id),
          },
          h('td', { class: 'num' }, String(pt.idx ?? '')),
          ['L', 'h', 'E_cb', 's_cb'].map((k) => h('td', { class: 'num' }, num(pt[k], 4))),
          h('td', { class: 'num' }, isNum(pt.N) ? String(pt.N) : '–'),
          h('td', null, statusBadge(pt.status), pt.bracketed === false && pt.status === 'running' ? h('span', { class: 'note' }, ' bracketing') : null),
          h('td', { class: 'num' }, num(pt.F_ex, 4)),
          h('td', { class: 'num' }, isNum(pt.lo) || isNum(pt.hi) ? `[${num(pt.lo, 3)}, ${isNum(pt.hi) ? num(pt.hi, 3) : '∞'})` : '–'),
          h('td', { class: 'num' }, isNum(pt.w_rel) ? `${num(100 * pt.w_rel, 2)} %` : '–'),
          h('td', { class: 'num' }, `${pt.runs ?? 0}${pt.undecided ? ` (${pt.undecided} undecided)` : ''}`),
          h('td', { class: 'num' }, duration(pt.cpu_s)),
        );
        if (pt.message) tr.title = pt.message;
        return tr;
      }),
    );
  }

  function choosePoint(pid) {
    if (String(pid) === String(state.pointId)) return;
    state.pointId = String(pid);
    state.chosen.clear();
    state.defaulted = false;
    state.runs = [];
    setQuery();
    renderPoints();
    refreshPoint().catch((err) => showMessage(err.message));
  }

  function renderFit(fit, why) {
    if (!fit) {
      fill(fitBox, h('p', { class: 'note' }, `No fit yet${why ? `: ${why}` : '.'}`));
      sectionsNote.textContent = 'No sections yet.';
      for (const c of sectionsBox.children) destroyPlot(c.querySelector('.plot'));
      fill(sectionsBox);
      collapseNote.textContent = 'No master fit yet.';
      collapsePlot(collapseBox, []);
      return;
    }
    // Constants, with the model each belongs to, and the verdict.
    let lastModel = null;
    const rows = fit.constants.map((c) => {
      const first = c.model !== lastModel;
      lastModel = c.model;
      return h(
        'tr',
        { class: first ? 'group-start' : '' },
        h('td', null, first ? h('strong', null, c.model) : ''),
        h('td', { class: 'note' }, first ? c.formula : ''),
        h('td', { class: 'name' }, c.name),
        h('td', { class: 'num' }, c.value === null ? '–' : withErr(c.value, c.error)),
        h('td', { class: 'num' }, isNum(c.lo95) && isNum(c.hi95) ? `[${num(c.lo95, 4)}, ${num(c.hi95, 4)}]` : '–'),
        h('td', { class: 'note' }, c.note || ''),
      );
    });
    const verdictClass = fit.consistent === true ? 'good' : fit.consistent === false ? 'bad' : '';
    fill(fitBox,
      rows.length
        ? h(
            'table',
            { class: 'grid fit-table', id: 'constants' },
            h('thead', null, h('tr', null, h('th', null, 'model'), h('th', null, 'form'), h('th', null, 'constant'),
              h('th', { class: 'num' }, 'value ± std. error'), h('th', { class: 'num' }, '95 % interval'), h('th', null, ''))),
            h('tbody', null, rows),
          )
        : h('p', { class: 'note' }, 'No constants fitted yet.'),
      fit.verdict ? h('div', { class: `verdict ${verdictClass}`, id: 'verdict' }, h('strong', null, 'Consistency: '), fit.verdict) : null,
      fit.notes.length ? h('ul', { class: 'note fit-notes' }, fit.notes.map((n) => h('li', null, n))) : null,
    );
    // Sections: one plot each, kept across refreshes.
    sectionsNote.textContent = fit.sections.length ? '' : 'No section (points that differ in one parameter only) has been fitted yet.';
    const keep = new Map([...sectionsBox.children].map((c) => [c.dataset.key, c]));
    const cards = fit.sections.map((sec) => {
      const card = keep.get(sec.key) ||
        h('div', { class: 'plot-card section', 'data-key': sec.key }, h('h3', null), h('div', { class: 'plot' }), h('div', { class: 'caption' }));
      keep.delete(sec.key);
      return card;
    });
    for (const c of keep.values()) destroyPlot(c.querySelector('.plot'));
    fill(sectionsBox, ...cards);
    fit.sections.forEach((sec, i) => {
      cards[i].querySelector('h3').textContent = sec.title;
      phasePlot(cards[i].querySelector('.plot'), sec);
      cards[i].querySelector('.caption').textContent = sec.caption || '';
    });
    // Collapse.
    const n = fit.collapse.reduce((a, g) => a + g.points.length, 0);
    collapseNote.textContent = n ? '' : 'No master fit yet (it needs more bracketed points than constants).';
    collapsePlot(collapseBox, fit.collapse);
  }

  function renderRuns() {
    const pt = state.points.find((p) => String(p.id) === String(state.pointId));
    if (!pt) {
      pointTitle.textContent = 'Runs';
      fill(runsBody);
      traceNote.textContent = 'Choose a point above to see its runs.';
      tracePlot(traceBox, []);
      return;
    }
    pointTitle.textContent = `Runs of point ${pt.idx ?? ''} (${pointLabel(pt)})`;
    fill(runsBody,
      ...state.runs.map((r) => {
        const rid = String(r.id);
        const box = h('input', {
          type: 'checkbox',
          class: 'run-pick',
          checked: state.chosen.has(rid),
          'aria-label': `draw run ${rid}`,
          onclick: (ev) => {
            ev.stopPropagation();
            toggleRun(rid, ev.target.checked);
          },
        });
        return h(
          'tr',
          { class: `clickable${state.chosen.has(rid) ? ' selected' : ''}`, 'data-run': rid, onclick: () => toggleRun(rid, !state.chosen.has(rid)) },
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
      }),
    );
  }

  function toggleRun(rid, on) {
    if (on) state.chosen.add(rid);
    else state.chosen.delete(rid);
    setQuery();
    renderRuns();
    refreshTraces().catch((err) => showMessage(err.message));
  }

  async function refreshPoint() {
    if (!state.pointId) {
      renderRuns();
      return;
    }
    const runs = runsOf(await api.pointRuns(id, state.pointId));
    if (state.destroyed) return;
    state.runs = runs;
    // By default draw the point's finished runs: the decided ones first (flowing and
    // arrested, nearest F_ex first), then undecided ones, at most MAX_TRACES.
    if (!state.chosen.size && !state.defaulted) {
      const pt = state.points.find((p) => String(p.id) === String(state.pointId));
      const F = pt && isNum(pt.F_ex) ? pt.F_ex : null;
      const near = (r) => (F === null ? 0 : Math.abs(r.F - F));
      const done = runs.filter((r) => r.status === 'done');
      const decided = done.filter((r) => r.outcome === 'flowing' || r.outcome === 'arrested').sort((a, b) => near(a) - near(b));
      const other = done.filter((r) => !decided.includes(r)).sort((a, b) => near(a) - near(b));
      for (const r of [...decided, ...other].slice(0, MAX_TRACES)) state.chosen.add(String(r.id));
      if (state.chosen.size) state.defaulted = true;
      setQuery();
    }
    renderRuns();
    await refreshTraces();
  }

  async function refreshTraces() {
    const wanted = state.runs.filter((r) => state.chosen.has(String(r.id)));
    for (const r of wanted) {
      const rid = String(r.id);
      const cached = state.series.get(rid);
      // A run's series is fetched once per state it is in (a finished run's never changes).
      if (cached && (FINAL_RUN.has(cached.status) || cached.status === r.status)) continue;
      if (r.status === 'queued') continue;
      try {
        const full = await api.run(rid, true);
        state.series.set(rid, { ...r, ...(full?.run || full) });
      } catch (err) {
        if (!(err instanceof ApiError && err.status === 404)) throw err;
      }
      if (state.destroyed) return;
    }
    const drawn = wanted.map((r) => state.series.get(String(r.id))).filter((r) => r && r.series);
    traceNote.textContent = wanted.length
      ? drawn.length < wanted.length
        ? `${wanted.length - drawn.length} of the chosen runs have no E_y(t) yet.`
        : ''
      : 'Tick runs in the table to draw their E_y(t).';
    tracePlot(traceBox, drawn);
  }

  async function refresh() {
    let s, pts;
    try {
      [s, pts] = await Promise.all([api.study(id), api.points(id)]);
    } catch (err) {
      if (err instanceof ApiError && err.status === 404) {
        title.textContent = `Study #${id}`;
        showMessage(`No study #${id}.`);
        return;
      }
      throw err;
    }
    if (state.destroyed) return;
    state.study = s;
    state.points = pointsOf(pts);
    renderHeader(s);
    renderPoints();
    // The fit changes only when a point's estimate does: fetch it again only then.
    const stamp = JSON.stringify(state.points.map((p) => [p.id, p.status, p.F_ex, p.lo, p.hi]));
    if (stamp !== state.fitStamp) {
      let fit = null, why = '';
      try {
        fit = fitOf(await api.fit(id), state.points);
      } catch (err) {
        if (!(err instanceof ApiError && err.status === 404)) throw err;
        why = err.message;
      }
      if (state.destroyed) return;
      state.fitStamp = stamp;
      renderFit(fit, why);
    }
    if (!state.pointId && state.points.length) {
      const first = state.points.find((p) => p.status === 'complete') || state.points[0];
      state.pointId = String(first.id);
      setQuery();
      renderPoints();
    }
    await refreshPoint();
  }

  return {
    refresh,
    onQuery(q) {
      const pid = q.get('point');
      if (pid && pid !== String(state.pointId)) choosePoint(pid);
    },
    destroy() {
      state.destroyed = true;
      for (const el of root.querySelectorAll('.plot')) destroyPlot(el);
    },
  };
}
