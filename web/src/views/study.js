// One study: progress, the fitted constants and the consistency verdict, the phase boundary
// of each section, the master collapse, the points, and per point its runs and the E_y(t)
// traces of the chosen runs. This file keeps the state and fetches; the parts are drawn by
// study_header.js, study_fit.js, study_points.js and study_runs.js.
import { api, ApiError, workers } from '../api.js';
import { FINAL_RUN } from '../util.js';
import { pointsOf, runsOf, fitOf, defaultTraceRuns } from '../model.js';
import { destroyPlot } from '../plots.js';
import { studyHash } from '../route.js';
import { studyHeader } from './study_header.js';
import { studyFit } from './study_fit.js';
import { pointsTable } from './study_points.js';
import { runsPanel } from './study_runs.js';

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

  const header = studyHeader(id, onCancel, onRetry);
  const fit = studyFit();
  const points = pointsTable(choosePoint);
  const runs = runsPanel(toggleRun);
  root.append(...header.elements, ...fit.elements, points.element, runs.element);

  async function onCancel() {
    if (!confirm(`Cancel study #${id}? Its unfinished points stop; finished runs are kept.`)) return;
    header.cancelBtn.disabled = true;
    try {
      await api.cancel(id);
      await refresh();
    } catch (err) {
      header.showMessage(`Cancel failed: ${err.message}`);
    } finally {
      header.cancelBtn.disabled = false;
    }
  }

  // What the retry did is said as soon as the daemon answers (a refresh on a busy machine can
  // take seconds), and a refresh that fails afterwards does not call the retry refused.
  async function onRetry() {
    header.retryBtn.disabled = true;
    try {
      let r;
      try {
        r = await api.retry(id);
      } catch (err) {
        header.showMessage(`The retry was refused: ${err.message}`);
        return;
      }
      const n = r?.retried || {};
      const said = `Retried: ${n.runs_requeued ?? 0} failed run(s) queued again, ${n.points_reopened ?? 0} failed point(s) running again.`;
      header.showMessage(said);
      try {
        await refresh();
      } catch (err) {
        header.showMessage(`${said} The page could not refresh: ${err.message}`);
      }
    } finally {
      header.retryBtn.disabled = false;
    }
  }

  function setQuery() {
    const q = new URLSearchParams();
    if (state.pointId) q.set('point', state.pointId);
    if (state.chosen.size) q.set('runs', [...state.chosen].join(','));
    const hash = studyHash(location.hash, id, q);
    if (hash && location.hash !== hash) history.replaceState(null, '', hash);
  }

  const chosenPoint = () => state.points.find((p) => String(p.id) === String(state.pointId));
  const renderPoints = () => points.render(state.points, state.pointId);
  const renderRuns = () => runs.render(chosenPoint(), state.runs, state.chosen, state.observation, state.prior);

  function choosePoint(pid) {
    if (String(pid) === String(state.pointId)) return;
    state.pointId = String(pid);
    state.chosen.clear();
    state.defaulted = false;
    state.runs = [];
    state.observation = null;
    state.prior = null;
    setQuery();
    renderPoints();
    refreshPoint().catch((err) => header.showMessage(err.message));
  }

  function toggleRun(rid, on) {
    if (on) state.chosen.add(rid);
    else state.chosen.delete(rid);
    setQuery();
    renderRuns();
    refreshTraces().catch((err) => header.showMessage(err.message));
  }

  async function refreshPoint() {
    if (!state.pointId) {
      renderRuns();
      return;
    }
    // The point's detail: its runs and F_ex against observation time.
    const detail = await api.point(id, state.pointId);
    const list = runsOf(detail);
    if (state.destroyed) return;
    state.runs = list;
    state.observation = detail?.observation_time ?? null;
    state.prior = detail?.location_prior ?? null;
    if (!state.chosen.size && !state.defaulted) {
      for (const rid of defaultTraceRuns(list, chosenPoint()?.F_ex, MAX_TRACES)) state.chosen.add(rid);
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
    runs.drawTraces(drawn, wanted.length);
  }

  async function refresh() {
    let s, pts;
    try {
      [s, pts] = await Promise.all([api.study(id), api.points(id)]);
    } catch (err) {
      if (err instanceof ApiError && err.status === 404) {
        header.notFound();
        return;
      }
      throw err;
    }
    if (state.destroyed) return;
    state.study = s;
    state.points = pointsOf(pts);
    header.render(s, state.workers);
    renderPoints();
    // The fit changes only when a point's estimate does: fetch it again only then.
    const stamp = JSON.stringify(state.points.map((p) => [p.id, p.status, p.F_ex, p.lo, p.hi]));
    if (stamp !== state.fitStamp) {
      let answer = null, why = '';
      try {
        answer = fitOf(await api.fit(id), state.points);
      } catch (err) {
        if (!(err instanceof ApiError && err.status === 404)) throw err;
        why = err.message;
      }
      if (state.destroyed) return;
      state.fitStamp = stamp;
      fit.render(answer, why);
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
