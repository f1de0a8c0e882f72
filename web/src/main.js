// The dashboard: a hash router over three views (the study list, one study, the submit
// form), each refreshed by polling the API while it is the visible view.
import './style.css';
import { listView } from './views/list.js';
import { studyView } from './views/study.js';
import { submitView } from './views/submit.js';
import { h } from './util.js';
import { parseHash as parse } from './route.js';

const POLL_MS = 3000;
const app = document.getElementById('app');
const conn = document.getElementById('conn');

let current = null;   // { view, token }
let timer = null;
let token = 0;

const parseHash = () => parse(location.hash);

function route() {
  const { parts, query } = parseHash();
  if (parts[0] === 'study' && parts[1]) return { name: 'study', make: (el) => studyView(el, parts[1], query) };
  if (parts[0] === 'submit') return { name: 'submit', make: (el) => submitView(el, query) };
  return { name: 'list', make: (el) => listView(el, query) };
}

function setConn(ok, text) {
  conn.textContent = text;
  conn.className = `conn ${ok ? 'ok' : 'bad'}`;
}

async function tick(my) {
  clearTimeout(timer);
  if (!current || my !== token) return;
  if (!document.hidden && current.view.refresh) {
    try {
      await current.view.refresh();
      if (my !== token) return;
      setConn(true, `updated ${new Date().toLocaleTimeString()}`);
    } catch (err) {
      if (my !== token) return;
      setConn(false, err.message || String(err));
    }
  }
  if (my === token && current.view.poll !== false) timer = setTimeout(() => tick(my), POLL_MS);
}

function show() {
  const r = route();
  // Same study, only the query changed (a point or run chosen): let the view handle it.
  if (current && current.name === r.name && r.name === 'study' && current.view.onQuery) {
    const { parts, query } = parseHash();
    if (current.id === parts[1]) {
      current.view.onQuery(query);
      return;
    }
  }
  token += 1;
  clearTimeout(timer);
  if (current?.view.destroy) current.view.destroy();
  app.replaceChildren();
  const el = h('div', { class: `view view-${r.name}` });
  app.append(el);
  current = { name: r.name, id: parseHash().parts[1], view: r.make(el) };
  for (const a of document.querySelectorAll('[data-nav]')) a.classList.toggle('active', a.dataset.nav === r.name);
  window.scrollTo(0, 0);
  tick(token);
}

window.addEventListener('hashchange', show);
document.addEventListener('visibilitychange', () => {
  if (!document.hidden) tick(token);
});
show();
