// The fit of a study: the fitted constants with the consistency verdict, one phase-boundary
// plot per section (kept across refreshes), and the master collapse. Draws what
// model.js's fitOf made of the API's answer.
import { h, fill, num, isNum, withErr } from '../util.js';
import { phasePlot, collapsePlot, finiteSizePlot, destroyPlot } from '../plots.js';

function constantsTable(constants) {
  let lastModel = null;
  const rows = constants.map((c) => {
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
  if (!rows.length) return h('p', { class: 'note' }, 'No constants fitted yet.');
  return h(
    'table',
    { class: 'grid fit-table', id: 'constants' },
    h('thead', null, h('tr', null, h('th', null, 'model'), h('th', null, 'form'), h('th', null, 'constant'),
      h('th', { class: 'num' }, 'value ± std. error'), h('th', { class: 'num' }, '95 % interval'), h('th', null, ''))),
    h('tbody', null, rows),
  );
}

// One card per item (a section, a finite-size model), reused by its key so that a plot is
// updated in place; draw(plotElement, item) draws it.
function renderCards(box, items, cls, draw) {
  const keep = new Map([...box.children].map((c) => [c.dataset.key, c]));
  const cards = items.map((it) => {
    const card = keep.get(it.key) ||
      h('div', { class: `plot-card ${cls}`, 'data-key': it.key }, h('h3', null), h('div', { class: 'plot' }), h('div', { class: 'caption' }));
    keep.delete(it.key);
    return card;
  });
  for (const c of keep.values()) destroyPlot(c.querySelector('.plot'));
  fill(box, ...cards);
  items.forEach((it, i) => {
    cards[i].querySelector('h3').textContent = it.title;
    draw(cards[i].querySelector('.plot'), it);
    cards[i].querySelector('.caption').textContent = it.caption || '';
  });
}

function renderSections(box, note, sections) {
  note.textContent = sections.length ? '' : 'No section (points that differ in one parameter only) has been fitted yet.';
  renderCards(box, sections, 'section', phasePlot);
}

function renderFiniteSize(card, box, fits) {
  card.hidden = !fits.length;
  renderCards(box, fits, 'finite-size', finiteSizePlot);
}

export function studyFit() {
  const fitBox = h('div', { id: 'fit' }, h('p', { class: 'note' }, 'No fit yet.'));
  const sectionsBox = h('div', { class: 'plots', id: 'sections' });
  const sectionsNote = h('p', { class: 'note' });
  const collapseBox = h('div', { class: 'plot', id: 'collapse-plot' });
  const collapseNote = h('p', { class: 'note' });
  const finiteBox = h('div', { class: 'plots', id: 'finite-size' });
  const finiteCard = h(
    'div',
    { class: 'card', hidden: true },
    h('h2', null, 'Finite size'),
    h('p', { class: 'note' }, 'F_ex L against 1/L for each section of L, with the finite-size model F_ex L = c0 + c1 / L (+ c2 / L² when an F-test at the 5 % level asks for it) and its 95 % band; c0 is F_ex L extrapolated to L → ∞. The theory has F_ex L independent of L.'),
    finiteBox,
  );

  const constantsCard = h('div', { class: 'card' }, h('h2', null, 'Fitted constants'), fitBox);

  function render(fit, why) {
    if (!fit) {
      fill(fitBox, h('p', { class: 'note' }, `No fit yet${why ? `: ${why}` : '.'}`));
      sectionsNote.textContent = 'No sections yet.';
      for (const c of sectionsBox.children) destroyPlot(c.querySelector('.plot'));
      fill(sectionsBox);
      collapseNote.textContent = 'No master fit yet.';
      collapsePlot(collapseBox, []);
      renderFiniteSize(finiteCard, finiteBox, []);
      return;
    }
    const verdictClass = fit.consistent === true ? 'good' : fit.consistent === false ? 'bad' : '';
    fill(fitBox,
      constantsTable(fit.constants),
      fit.verdict ? h('div', { class: `verdict ${verdictClass}`, id: 'verdict' }, h('strong', null, 'Consistency: '), fit.verdict) : null,
      fit.notes.length ? h('ul', { class: 'note fit-notes' }, fit.notes.map((n) => h('li', null, n))) : null,
    );
    renderSections(sectionsBox, sectionsNote, fit.sections);
    const n = fit.collapse.reduce((a, g) => a + g.points.length, 0);
    collapseNote.textContent = n ? '' : 'No master fit yet (it needs more bracketed points than constants).';
    collapsePlot(collapseBox, fit.collapse);
    renderFiniteSize(finiteCard, finiteBox, fit.finiteSize || []);
    // Lead with the fits the study identifies: a study whose points fix no constant of the
    // collapse models (a section of L) opens with its finite-size fit.
    const parent = constantsCard.parentNode;
    const lead = !fit.constants.length && (fit.finiteSize || []).length;
    if (parent && lead && finiteCard.nextSibling !== constantsCard) parent.insertBefore(finiteCard, constantsCard);
  }

  return {
    elements: [
      constantsCard,
      h('div', { class: 'card' }, h('h2', null, 'Phase boundary by section'), sectionsNote, sectionsBox),
      h(
        'div',
        { class: 'card' },
        h('h2', null, 'Master collapse'),
        h('p', { class: 'note' }, 'Measured F_ex L against the master model F_ex L = (1 + χ h / s_cb) ã E_cb + b̃ h; the bars are the estimate\u2019s interval. On the dashed diagonal the model holds.'),
        collapseNote,
        h('div', { class: 'plot-card' }, collapseBox),
      ),
      finiteCard,
    ],
    render,
  };
}
