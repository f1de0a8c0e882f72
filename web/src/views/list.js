// The list of studies: status, progress, runs, CPU time, estimated time remaining. Loaded a
// page at a time, newest first (GET /api/studies?limit=&order=desc, then &before=) so that a
// store with thousands of studies stays quick: the pages shown are polled, older ones are
// loaded on demand.
import { api } from '../api.js';
import { h, fill, duration, when, statusBadge, progressBar } from '../util.js';
import { studyPages, progressOf, runsText, time } from '../model.js';

const PAGE = 50;

// query: the view's address query; page=N sets the page size (1 to 1000).
export function listView(root, query) {
  const asked = Number(query?.get('page'));
  const pageSize = Number.isInteger(asked) && asked >= 1 && asked <= 1000 ? asked : PAGE;
  const cursors = [null]; // the before= of each page shown (null: the newest)
  let next = null; // the before= of the page after the last one shown (null: none)
  const body = h('tbody');
  const empty = h('p', { class: 'empty', hidden: true }, 'No studies yet. ', h('a', { href: '#/submit' }, 'Submit one.'));
  const moreNote = h('span', { class: 'note' });
  const moreBtn = h('button', { type: 'button', id: 'load-more', onclick: loadMore }, `Load ${pageSize} older`);
  const more = h('div', { class: 'load-more', hidden: true }, moreBtn, ' ', moreNote);
  let view = null;

  async function loadMore() {
    if (next === null) return;
    cursors.push(next);
    moreBtn.disabled = true;
    try {
      await view.refresh();
    } finally {
      moreBtn.disabled = false;
    }
  }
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
    more,
    empty,
  );

  view = {
    async refresh() {
      const pages = await Promise.all(cursors.map((before) => api.studies(pageSize, before)));
      const merged = studyPages(pages);
      const studies = merged.studies;
      next = merged.next;
      more.hidden = next === null;
      moreNote.textContent = `${studies.length} studies shown, newest first; older ones before #${next}.`;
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
              progressBar(p.points_complete, p.points_total, p.points_failed, p.points_running),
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
  return view;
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
