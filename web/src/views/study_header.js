// The head of a study's page: its name and status, the cancel button, the retry button (a
// study with failed points that is not canceled), its message, and the progress figures.
import { h, fill, duration, when, statusBadge, progressBar, FINAL_STUDY } from '../util.js';
import { progressOf, time } from '../model.js';
import { remainingText } from './list.js';

export function studyHeader(id, onCancel, onRetry) {
  const title = h('h1', null, `Study #${id}`);
  const cancelBtn = h('button', { class: 'button danger', id: 'cancel', hidden: true, onclick: onCancel }, 'Cancel study');
  const retryBtn = h('button', { class: 'button', id: 'retry', hidden: true, onclick: onRetry,
    title: 'Failed runs go back to the queue and failed points run again (POST /api/studies/{id}/retry)' }, 'Retry failed');
  const message = h('div', { class: 'error-box', hidden: true });
  const stats = h('div', { class: 'stats' });

  // What the user's last action came to (a retry's counts, a refused cancel) stays up for a
  // while; the study's own message would otherwise replace it at the next poll (3 s).
  const NOTICE_MS = 20000;
  let notice = '';
  let noticeUntil = 0;
  let studyMessage = '';
  function paint() {
    // Both when both are there: a notice must not hide that the study failed meanwhile.
    const text = [notice && Date.now() < noticeUntil ? notice : '', studyMessage].filter(Boolean).join(' ');
    message.hidden = !text;
    message.textContent = text || '';
  }
  function showMessage(text) {
    notice = text || '';
    noticeUntil = Date.now() + NOTICE_MS;
    paint();
  }

  function render(s, workers) {
    const p = progressOf(s);
    fill(title, `Study #${s.id ?? id}: ${s.name || '(unnamed)'} `, statusBadge(s.status));
    cancelBtn.hidden = FINAL_STUDY.has(s.status);
    // Failed points only: a failed run of a complete point (continued for another study) is
    // that study's to retry.
    retryBtn.hidden = s.status === 'canceled' || !(p.points_failed > 0);
    studyMessage = s.message && s.status !== 'complete' ? s.message : '';
    paint();
    const stat = (k, v, t) => h('div', { class: 'stat', title: t || '' }, h('div', { class: 'k' }, k), h('div', { class: 'v' }, v));
    fill(stats,
      h('div', { class: 'stat', style: { gridColumn: 'span 2' } }, h('div', { class: 'k' }, 'points done / total'),
        progressBar(p.points_complete, p.points_total, p.points_failed, p.points_running)),
      stat('runs done / running / queued', `${p.runs_done} / ${p.runs_running} / ${p.runs_queued}${p.runs_failed ? `, ${p.runs_failed} failed` : ''}`),
      stat('CPU time', duration(p.cpu_s), 'CPU time of the finished runs'),
      stat('estimated remaining', remainingText(s, p, workers)),
      stat('submitted', when(time(s, 'created'))),
      stat(FINAL_STUDY.has(s.status) ? 'finished' : 'updated', when(FINAL_STUDY.has(s.status) ? time(s, 'finished') ?? time(s, 'updated') : time(s, 'updated'))),
    );
    if (s.description) stats.append(h('div', { class: 'stat', style: { gridColumn: '1 / -1' } }, h('div', { class: 'note' }, s.description)));
  }

  return {
    elements: [h('div', { class: 'head' }, title, retryBtn, cancelBtn), message, h('div', { class: 'card' }, stats)],
    cancelBtn,
    retryBtn,
    showMessage,
    render,
    notFound() {
      title.textContent = `Study #${id}`;
      showMessage(`No study #${id}.`);
    },
  };
}
