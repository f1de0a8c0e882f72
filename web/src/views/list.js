// The list of studies: status, progress, runs, CPU time, estimated time remaining.
import { api } from '../api.js';
import { h, fill, duration, when, statusBadge, progressBar } from '../util.js';
import { studiesOf, progressOf, runsText, time } from '../model.js';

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
          h('th', { class: 'wide', title: 'points done / total, and runs finished / expected in all' }, 'progress'),
          h('th', { title: 'runs done / running / queued (failed)' }, 'runs done / running / queued'),
          h('th', { class: 'num', title: 'CPU time of the finished runs' }, 'CPU time'),
          h('th', { class: 'num', title: 'estimated time still to go on the workers (and its CPU time)' }, 'remaining'),
          h('th', null, 'submitted'),
        ),
      ),
      body,
    ),
    empty,
  );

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
            h(
              'td',
              { class: 'wide' },
              progressBar(p.points_done, p.points_total, p.points_failed, p.points_running),
              h('div', { class: 'note runs-progress' }, runsText(p)),
            ),
            h(
              'td',
              { class: 'runs' },
              `${p.runs_done} / ${p.runs_running} / ${p.runs_queued}`,
              p.runs_failed ? h('span', { class: 'failed-text' }, ` (${p.runs_failed} failed)`) : null,
            ),
            h('td', { class: 'num' }, duration(p.cpu_s)),
            h('td', { class: 'num' }, remainingText(s, p)),
            h('td', null, when(time(s, 'created'))),
          );
        }),
      );
    },
  };
}

// Estimated time to go on the daemon's workers, its CPU time and the runs it stands for.
export function remainingText(s, p) {
  if (['complete', 'failed', 'canceled'].includes(s.status)) return '–';
  if (p.remaining_s === null || p.remaining_cpu_s === null) {
    return p.runs_to_go === null ? 'no estimate yet' : `~${p.runs_to_go} runs`;
  }
  const on = p.workers > 1 ? ` on ${p.workers} workers` : '';
  return `≈ ${duration(p.remaining_s)}${on} (${duration(p.remaining_cpu_s)} CPU, ~${p.runs_to_go} runs)`;
}
