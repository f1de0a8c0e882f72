// Submit a study spec: paste JSON or start from one of the repository's ready specs.
// Errors come back inline: the JSON's own syntax error with its line, or the API's 422
// {"error": {"code", "message", "fields": [{"field", "reason"}]}} as a list of fields.
import { api, readySpecs, readySpecText, ApiError } from '../api.js';
import { h, fill, isNum } from '../util.js';

export function submitView(root) {
  const picker = h('select', { id: 'spec-pick', 'aria-label': 'ready study specs' }, h('option', { value: '' }, 'loading…'));
  const area = h('textarea', {
    id: 'spec-text',
    spellcheck: false,
    rows: 22,
    placeholder: '{\n  "name": "my study",\n  ...\n}',
  });
  const errors = h('div', { id: 'spec-errors', class: 'errors', role: 'alert', hidden: true });
  const ok = h('div', { id: 'spec-ok', class: 'ok-box', hidden: true });
  const submit = h('button', { id: 'spec-submit', class: 'button primary', type: 'submit' }, 'Submit');
  const describe = h('p', { class: 'note', id: 'spec-desc' });

  function showErrors(title, list) {
    errors.hidden = false;
    ok.hidden = true;
    fill(errors,
      h('strong', null, title),
      list.length
        ? h(
            'ul',
            null,
            list.map((f) => h('li', { class: 'field-error' }, f.field ? h('code', null, f.field) : null, f.field ? ': ' : '', f.reason || '')),
          )
        : null,
    );
    area.classList.add('invalid');
  }
  function clearErrors() {
    errors.hidden = true;
    fill(errors);
    area.classList.remove('invalid');
  }

  async function onSubmit(ev) {
    ev.preventDefault();
    clearErrors();
    ok.hidden = true;
    const text = area.value;
    try {
      JSON.parse(text);
    } catch (err) {
      showErrors('The spec is not valid JSON', [{ field: lineOf(text, err), reason: err.message }]);
      return;
    }
    submit.disabled = true;
    try {
      const res = await api.submit(text);
      const id = res?.id ?? res?.study?.id;
      ok.hidden = false;
      const n = res?.points_total;
      fill(ok,
        h('span', null, 'Study submitted',
          id !== undefined ? [' as ', h('a', { href: `#/study/${id}` }, `#${id}`)] : '',
          isNum(n) ? ` with ${n} point${n === 1 ? '' : 's'}` : '', '.'),
      );
    } catch (err) {
      if (err instanceof ApiError && err.status && err.fields.length) {
        const n = err.fields.length;
        showErrors(`The daemon refused the spec: ${n} error${n === 1 ? '' : 's'}`, err.fields);
      } else if (err instanceof ApiError && err.status) showErrors(`Refused: ${err.message}`, []);
      else showErrors(err.message || String(err), []);
    } finally {
      submit.disabled = false;
    }
  }

  async function loadReady() {
    let list = [];
    try {
      list = await readySpecs();
    } catch {
      list = [];
    }
    fill(picker,
      h('option', { value: '' }, list.length ? '— start from a ready spec —' : 'no ready specs in this build'),
      list.map((s) => h('option', { value: s.file }, `${s.file} — ${s.name}`)),
    );
    picker._list = list;
  }
  picker.addEventListener('change', async () => {
    const file = picker.value;
    if (!file) return;
    clearErrors();
    try {
      area.value = await readySpecText(file);
      const s = (picker._list || []).find((x) => x.file === file);
      describe.textContent = s?.description || '';
    } catch (err) {
      showErrors(err.message, []);
    }
  });

  root.append(
    h('div', { class: 'head' }, h('h1', null, 'Submit a study')),
    h(
      'form',
      { class: 'submit-form', id: 'spec-form', onsubmit: onSubmit },
      h('label', { class: 'row' }, 'Ready specs (the repository\'s studies/*.json): ', picker),
      describe,
      h('label', { for: 'spec-text' }, 'Spec (JSON):'),
      area,
      errors,
      ok,
      h('div', { class: 'row' }, submit, h('span', { class: 'note' }, ' The daemon validates the spec; nothing is queued unless it is accepted.')),
    ),
  );
  loadReady();
  return { poll: false };
}

// "line 3, column 7" for a JSON.parse error, when the message gives a position.
function lineOf(text, err) {
  const m = /position (\d+)/.exec(err.message);
  if (!m) return '';
  const pos = Number(m[1]);
  const before = text.slice(0, pos);
  const line = before.split('\n').length;
  const col = pos - before.lastIndexOf('\n');
  return `line ${line}, column ${col}`;
}
