// The list of studies: status, progress, runs, CPU time, estimated time remaining.
import { api, workers } from '../api.js';
import { h, fill, duration, when, statusBadge, progressBar } from '../util.js';
import { studiesOf, progressOf, time } from '../model.js';

export function listView(root) {
  const body = h('tbody');
  const empty = h('p', { class: 'empty', hidden: true }, 'No studies yet. ', h('a', { href: '#/submit' }, 'Submit one.'));
  root.append(
    h('div', { class: 'head' }, h('h1', null, 'Studies'), h('a', { class: 'button', href: '#/submit' }, 'Submit a study')),
    h(
      'table',
      { class: 'grid studies', id: 'studies' },
      h(
        'thead',
        null,
        h(
          'tr',
          null,
          h('th', null, '#'),
          h('th', null, 'name'),
          h('th', null, 'status'),
          h('th', { class: 'wide' }, 'points done / total'),
          h('th', { title: 'runs done / running / queued (failed)' }, 'runs done / running / queued'),
          h('th', { class: 'num', title: 'CPU time of the finished runs' }, 'CPU time'),
          h('th', { class: 'num', title: 'estimated CPU time still to go' }, 'remaining'),
          h('th', null, 'submitted'),
        ),
      ),
      body,
    ),
    empty,
  );

  let nworkers = 0;
  workers().then((n) => (nworkers = n));

  return {
    async refresh() {
      const studies = studiesOf(await api.studies());
      studies.sort((a, b) => b.id - a.id);
      empty.hidden = studies.length > 0;
      fill(body,
        ...studies.map((s) => {
          const p = progressOf(s);
          const href = `#/study/${s.id}`;
          return h(
            'tr',
            { class: `study-row st-row-${s.status}`, 'data-id': s.id },
            h('td', { class: 'num' }, h('a', { href }, String(s.id))),
            h('td', null, h('a', { href }, s.name || '(unnamed)'), s.message ? h('div', { class: 'note' }, s.message) : null),
            h('td', null, statusBadge(s.status)),
            h('td', { class: 'wide' }, progressBar(p.points_done, p.points_total, p.points_failed, p.points_running)),
            h(
              'td',
              { class: 'runs' },
              `${p.runs_done} / ${p.runs_running} / ${p.runs_queued}`,
              p.runs_failed ? h('span', { class: 'failed-text' }, ` (${p.runs_failed} failed)`) : null,
            ),
            h('td', { class: 'num' }, duration(p.cpu_s)),
            h('td', { class: 'num' }, remainingText(s, p, nworkers)),
            h('td', null, when(time(s, 'created'))),
          );
        }),
      );
    },
  };
}

// Estimated CPU time to go, and the wall-clock time it means with the executor's workers.
export function remainingText(s, p, nworkers = 0) {
  if (['complete', 'failed', 'canceled'].includes(s.status)) return '–';
  if (p.remaining_s === null) return 'no estimate yet';
  const cpu = `${duration(p.remaining_s)} CPU`;
  return nworkers > 0 ? `${cpu} (≈ ${duration(p.remaining_s / nworkers)} on ${nworkers} workers)` : cpu;
}
