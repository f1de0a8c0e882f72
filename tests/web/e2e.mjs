// End-to-end test of the web page in headless Chromium (Debian's /usr/bin/chromium, driven by
// playwright-core from web/node_modules; no browser download). Against a daemon that serves
// the page at BASE and holds the finished study STUDY:
//   node tests/web/e2e.mjs --base http://127.0.0.1:PORT --study ID --artifacts DIR
//        [--bad-spec FILE] [--good-spec FILE] [--web-src web/] [--chromium /usr/bin/chromium]
// Checks: the list shows the study with its status and progress; the study page draws every
// plot (uPlot canvases of non-zero size whose plot area has ink in the data's colours, the
// E_y axis on a log scale); it polls with GETs only; a bad spec in the form shows the API's
// field errors inline, and a spec that is not JSON shows where; a good spec (--good-spec) is
// accepted and its study canceled with the page's button; a failed study (--retry-study) is
// retried with the page's button and completes; the survival plot of the chosen
// point; the list a page at a time, newest first (#/?page=1, load older); no page error. Screenshots go
// to DIR (list, study, survival, sections, collapse, runs, runs-new-series, submit-error, list-pages). Prints one line per check and
// 'N passed, M failed'; exits non-zero on a failure.
import fs from 'node:fs';
import os from 'node:os';
import path from 'node:path';
import { createRequire } from 'node:module';
import { fileURLToPath } from 'node:url';

const here = path.dirname(fileURLToPath(import.meta.url));
const args = process.argv.slice(2);
const opt = (name, def) => {
  const i = args.indexOf(name);
  return i >= 0 && i + 1 < args.length ? args[i + 1] : def;
};
const BASE = opt('--base', 'http://127.0.0.1:8089').replace(/\/$/, '');
const STUDY = opt('--study', '7');
const ART = path.resolve(opt('--artifacts', 'build/web-artifacts'));
const BAD_SPEC = opt('--bad-spec', '');
const GOOD_SPEC = opt('--good-spec', '');
const RETRY_STUDY = opt('--retry-study', '');
const WEB = path.resolve(opt('--web-src', path.join(here, '../../web')));
const CHROMIUM = opt('--chromium', process.env.CHROMIUM || '/usr/bin/chromium');

const require = createRequire(path.join(WEB, 'package.json'));
const { chromium } = require('playwright-core');

fs.mkdirSync(ART, { recursive: true });
let passed = 0, failed = 0;
function check(name, ok, detail = '') {
  if (ok) passed++;
  else failed++;
  console.log(`${ok ? 'PASS' : 'FAIL'} ${name}${detail ? ` — ${detail}` : ''}`);
  return ok;
}

// What a uPlot chart inside `selector` shows: canvas size, its series, scales, and how many
// pixels of the plot area carry ink (not white, not the light grid), and of given colours.
async function plotInfo(page, selector, colours = []) {
  return page.evaluate(
    ({ selector, colours }) => {
      const box = document.querySelector(selector);
      if (!box) return { found: false };
      const canvas = box.querySelector('canvas');
      const u = box._plot?.u;
      if (!canvas || !u) return { found: !!canvas, plot: !!u };
      const ctx = canvas.getContext('2d');
      const { left, top, width, height } = u.bbox;
      const img = ctx.getImageData(Math.round(left), Math.round(top), Math.max(1, Math.round(width)), Math.max(1, Math.round(height))).data;
      const rgb = colours.map((c) => [1, 3, 5].map((i) => parseInt(c.slice(i, i + 2), 16)));
      let ink = 0;
      const hits = colours.map(() => 0);
      for (let i = 0; i < img.length; i += 4) {
        const [r, g, b, a] = [img[i], img[i + 1], img[i + 2], img[i + 3]];
        if (a < 128) continue;
        const max = Math.max(r, g, b), min = Math.min(r, g, b);
        if (max < 200 || max - min > 40) ink++;
        rgb.forEach((c, k) => {
          if (Math.abs(r - c[0]) + Math.abs(g - c[1]) + Math.abs(b - c[2]) < 60) hits[k]++;
        });
      }
      const rect = canvas.getBoundingClientRect();
      return {
        found: true,
        plot: true,
        cssWidth: rect.width,
        cssHeight: rect.height,
        series: u.series.length - 1,
        values: u.data.slice(1).reduce((n, s) => n + s.filter((v) => v !== null && v !== undefined).length, 0),
        yDistr: u.scales.y?.distr,
        axisLabels: u.axes.map((a) => a.label || ''),
        ink,
        hits,
      };
    },
    { selector, colours },
  );
}

const COL = { flowing: '#1f6fb4', arrested: '#c8322d', data: '#1b1b1b', fit: '#2a9d5c', diagonal: '#777777' };

const profile = fs.mkdtempSync(path.join(os.tmpdir(), 'wetsweep-chromium-'));
// A fresh profile of its own (playwright passes it as --user-data-dir).
const context = await chromium.launchPersistentContext(profile, {
  executablePath: CHROMIUM,
  headless: true,
  args: [
    '--headless', '--no-sandbox', '--disable-gpu', '--disable-background-networking',
    '--disable-component-update', '--no-first-run', '--disable-quic', '--disable-sync',
    '--disable-dev-shm-usage',
  ],
  viewport: { width: 1280, height: 900 },
  deviceScaleFactor: 1,
  timeout: 60000,
});
let exitCode = 1;
try {
  const page = context.pages()[0] || (await context.newPage());
  page.setDefaultTimeout(20000);
  const pageErrors = [];
  page.on('pageerror', (e) => pageErrors.push(`page error: ${e.message}`));
  page.on('console', (m) => {
    if (m.type() === 'error' && !/status of 4\d\d/.test(m.text())) pageErrors.push(`console: ${m.text()}`);
  });
  const requests = [];
  page.on('request', (r) => requests.push({ method: r.method(), url: r.url(), at: Date.now() }));
  const badResponses = [];
  page.on('response', (r) => {
    if (r.status() >= 500 || (r.status() === 404 && !/\/fit$/.test(r.url()))) badResponses.push(`${r.status()} ${r.url()}`);
  });

  // ---- the list ----
  await page.goto(`${BASE}/`, { waitUntil: 'load' });
  const row = page.locator(`#studies tr.study-row[data-id="${STUDY}"]`);
  await row.waitFor({ state: 'visible' }).catch(() => {});
  check('list shows the study', (await row.count()) === 1);
  const rowText = (await row.count()) ? await row.innerText() : '';
  check('list shows its status', /complete/.test(rowText), rowText.replace(/\s+/g, ' ').slice(0, 160));
  const bar = await page.locator(`#studies tr[data-id="${STUDY}"] .progress .done`).evaluate((e) => e.getBoundingClientRect().width).catch(() => 0);
  check('list shows a filled progress bar', bar > 0, `done bar ${bar.toFixed(0)} px`);
  await page.screenshot({ path: path.join(ART, 'list.png'), fullPage: true });

  // ---- the study page ----
  await page.locator(`#studies tr[data-id="${STUDY}"] a`).first().click();
  await page.waitForFunction(() => document.querySelector('#sections .plot canvas') && document.querySelector('#collapse-plot canvas'), null, { timeout: 30000 }).catch(() => {});
  await page.waitForFunction(
    () => {
      const b = document.querySelector('#trace-plot');
      return b && b._plot && b._plot.u.series.length > 1 && b._plot.u.data[0].length > 0;
    },
    null,
    { timeout: 30000 },
  ).catch(() => {});
  await page.waitForTimeout(300);

  const sections = await page.locator('#sections .plot').count();
  check('study page has a phase-boundary plot per section', sections >= 1, `${sections} section plots`);
  for (let i = 0; i < sections; i++) {
    const info = await plotInfo(page, `#sections .plot-card:nth-child(${i + 1}) .plot`, [COL.data, COL.fit]);
    check(
      `section plot ${i + 1} drawn`,
      info.plot && info.cssWidth > 100 && info.cssHeight > 100 && info.values > 0 && info.ink > 200 && info.hits[0] > 20,
      `size ${info.cssWidth}x${info.cssHeight}, ${info.values} values, ink ${info.ink}, data px ${info.hits?.[0]}, fit px ${info.hits?.[1]}, axes ${JSON.stringify(info.axisLabels)}`,
    );
    check(`section plot ${i + 1} has labelled axes with units`, info.plot && info.axisLabels.every((l) => /\[.+\]/.test(l)), JSON.stringify(info.axisLabels));
  }
  const col = await plotInfo(page, '#collapse-plot', [COL.diagonal, '#1f6fb4', '#c8322d', '#2a9d5c']);
  check(
    'collapse plot drawn (points and the diagonal)',
    col.plot && col.cssWidth > 100 && col.cssHeight > 100 && col.values > 0 && col.ink > 200 && col.hits[0] > 20 && col.hits.slice(1).some((n) => n > 20),
    `size ${col.cssWidth}x${col.cssHeight}, ${col.values} values, ink ${col.ink}, colour px ${JSON.stringify(col.hits)}`,
  );
  const fitRows = await page.locator('#constants tbody tr').count();
  check('fitted constants listed', fitRows >= 2, `${fitRows} constants`);
  const verdict = (await page.locator('#verdict').count()) ? await page.locator('#verdict').innerText() : '';
  check('consistency verdict in words', verdict.length > 20, verdict.slice(0, 160));
  const runRows = await page.locator('#runs tbody tr').count();
  check('runs of the chosen point listed', runRows >= 1, `${runRows} runs`);
  const runText = runRows ? await page.locator('#runs tbody').innerText() : '';
  check('runs show amplitude and outcome', /flowing|arrested/.test(runText));
  const tr = await plotInfo(page, '#trace-plot', [COL.flowing, COL.arrested]);
  check(
    'E_y(t) traces drawn on a log scale, coloured by outcome',
    tr.plot && tr.cssWidth > 100 && tr.values > 0 && tr.yDistr === 3 && tr.ink > 200 && tr.hits[0] + tr.hits[1] > 50,
    `size ${tr.cssWidth}x${tr.cssHeight}, ${tr.series} runs, ${tr.values} values, log=${tr.yDistr === 3}, flowing px ${tr.hits?.[0]}, arrested px ${tr.hits?.[1]}`,
  );
  // The survival plot beside F_ex against observation time: a step line per amplitude of the
  // point's observation_time.survival, in a ramp from the arrested red to the flowing blue.
  const obs = await page.evaluate(async ({ study }) => {
    const pid = new URLSearchParams(location.hash.split('?')[1] || '').get('point');
    const r = await fetch(`/api/studies/${study}/points/${pid}`);
    return (await r.json()).observation_time;
  }, { study: STUDY });
  const amplitudes = Array.isArray(obs?.survival) ? obs.survival.length : 0;
  const sv = await plotInfo(page, '#survival-plot', [COL.arrested, COL.flowing]);
  check(
    'survival plot drawn beside the observation-time table, a line per amplitude',
    amplitudes > 0 && sv.plot && sv.cssWidth > 100 && sv.cssHeight > 100 && sv.series === Math.min(10, amplitudes) && sv.values > 0 && sv.ink > 100,
    `${amplitudes} amplitudes in the answer, ${sv.series} lines, ${sv.values} values, ink ${sv.ink}, size ${sv.cssWidth}x${sv.cssHeight}`,
  );
  const svAxes = sv.axisLabels || [];
  check('survival plot axes: t with units, the fraction not yet arrested', svAxes[0] === 't  [√(d/g)]' && /not yet arrested/.test(svAxes[1] || ''), JSON.stringify(svAxes));
  const svRange = await page.evaluate(() => {
    const u = document.querySelector('#survival-plot')?._plot?.u;
    const ys = u ? u.data.slice(1).flat().filter((v) => v !== null && v !== undefined) : [];
    return { min: Math.min(...ys), max: Math.max(...ys), n: ys.length };
  });
  check('survival values are fractions starting at 1', svRange.n > 0 && svRange.max === 1 && svRange.min >= 0, JSON.stringify(svRange));
  await page.screenshot({ path: path.join(ART, 'study.png'), fullPage: true });
  await page.locator('#survival-plot').screenshot({ path: path.join(ART, 'survival.png') }).catch(() => {});
  for (const [sel, name] of [['#sections', 'sections.png'], ['#collapse-plot', 'collapse.png'], ['#point-card', 'runs.png']]) {
    await page.locator(sel).screenshot({ path: path.join(ART, name) }).catch(() => {});
  }

  // Polling: over the next 7 s the page asks again, and with GETs only.
  const t0 = Date.now();
  await page.waitForTimeout(7000);
  const polled = requests.filter((r) => r.at >= t0 && new URL(r.url).pathname.startsWith('/api/'));
  check('study page polls the API', polled.filter((r) => new URL(r.url).pathname === `/api/studies/${STUDY}`).length >= 2, `${polled.length} API requests in 7 s`);
  check('polling uses GET only', polled.every((r) => r.method === 'GET'), [...new Set(polled.map((r) => r.method))].join(','));

  // ---- E_y* and c1 beside E_y ----
  // Runs of this engine carry E_y_star and c1 in their series; runs stored before it do not.
  // Every other run's answer has the two columns removed here, as an old run's would be: the
  // plot must draw both kinds of run together.
  const withNew = new Set();
  await page.route(/\/api\/runs\/\d+\?series=1$/, async (route) => {
    const resp = await route.fetch();
    const body = await resp.json();
    const run = body?.run || body;
    if (run?.series?.E_y) {
      if (Number(run.id) % 2 === 0) {
        delete run.series.E_y_star;
        delete run.series.c1;
      } else if (run.series.E_y_star && run.series.c1) {
        withNew.add(String(run.id));
      }
    }
    await route.fulfill({ response: resp, json: body });
  });
  await page.goto(`${BASE}/#/`);
  await page.goto(`${BASE}/#/study/${STUDY}`);
  await page.waitForFunction(
    () => {
      const b = document.querySelector('#trace-plot');
      return b && b._plot && b._plot.u.series.some((s) => /E_y\*/.test(s.label || ''));
    },
    null,
    { timeout: 30000 },
  ).catch(() => {});
  await page.waitForTimeout(300);
  const nt = await plotInfo(page, '#trace-plot', [COL.flowing, COL.arrested]);
  const labels = await page.evaluate(() => document.querySelector('#trace-plot')?._plot?.u.series.map((s) => s.label || '') ?? []);
  const runsDrawn = labels.filter((l) => /^run \d+: F = /.test(l)).length;
  const stars = labels.filter((l) => /: E_y\*$/.test(l)).length, c1s = labels.filter((l) => /: c1$/.test(l)).length;
  check(
    'E_y* and c1 drawn beside E_y for the runs that have them, the others as before',
    withNew.size > 0 && runsDrawn > withNew.size && stars === withNew.size && c1s === withNew.size && nt.series === runsDrawn + 2 * withNew.size,
    `${runsDrawn} runs, ${stars} E_y*, ${c1s} c1 series (${withNew.size} runs with the columns)`,
  );
  check('c1 has its own axis with units', nt.axisLabels.includes('c1  [√(g d)]') && nt.yDistr === 3, JSON.stringify(nt.axisLabels));
  check('the traces with E_y* and c1 have ink in the outcome colours', nt.ink > 200 && nt.hits[0] + nt.hits[1] > 50,
    `flowing px ${nt.hits?.[0]}, arrested px ${nt.hits?.[1]}`);
  await page.locator('#point-card').screenshot({ path: path.join(ART, 'runs-new-series.png') }).catch(() => {});
  await page.unroute(/\/api\/runs\/\d+\?series=1$/);

  // ---- the submit form ----
  await page.goto(`${BASE}/#/submit`);
  await page.locator('#spec-text').waitFor();
  await page.waitForFunction(() => !/loading/.test(document.querySelector('#spec-pick option')?.textContent || 'loading'), null, { timeout: 10000 }).catch(() => {});
  const options = await page.locator('#spec-pick option').count();
  check('form offers the ready specs', options >= 2, `${options - 1} ready specs`);
  await page.locator('#spec-text').fill('{"name": "broken", ');
  await page.locator('#spec-submit').click();
  await page.locator('#spec-errors').waitFor({ state: 'visible' });
  const jsonErr = await page.locator('#spec-errors').innerText();
  check('text that is not JSON is refused with its position', /not valid JSON/i.test(jsonErr), jsonErr.replace(/\s+/g, ' ').slice(0, 120));

  let bad = BAD_SPEC ? fs.readFileSync(BAD_SPEC, 'utf8') : '{"name": "bad", "priority": 0, "grid": {}}';
  await page.locator('#spec-text').fill(bad);
  const posts = [];
  const onResp = (r) => {
    if (r.request().method() === 'POST') posts.push(r.status());
  };
  page.on('response', onResp);
  await page.locator('#spec-submit').click();
  await page.waitForFunction(() => document.querySelectorAll('#spec-errors li.field-error').length > 0, null, { timeout: 10000 }).catch(() => {});
  page.off('response', onResp);
  const errText = await page.locator('#spec-errors').innerText();
  const items = await page.locator('#spec-errors li.field-error').count();
  check('a bad spec gets 422 from the API', posts.includes(422), `POST answered ${posts.join(',')}`);
  check('its field errors are shown inline', items >= 1 && /priority/.test(errText), errText.replace(/\s+/g, ' ').slice(0, 200));
  await page.screenshot({ path: path.join(ART, 'submit-error.png'), fullPage: true });

  // A good spec is accepted, links to its study, and that study can be canceled from its page.
  if (GOOD_SPEC) {
    await page.locator('#spec-text').fill(fs.readFileSync(GOOD_SPEC, 'utf8'));
    await page.locator('#spec-submit').click();
    const link = page.locator('#spec-ok a');
    await link.waitFor({ state: 'visible', timeout: 10000 }).catch(() => {});
    const ok = (await link.count()) === 1;
    check('a good spec is accepted and links to its study', ok, ok ? await page.locator('#spec-ok').innerText() : await page.locator('#spec-errors').innerText().catch(() => ''));
    if (ok) {
      const newId = (await link.innerText()).replace('#', '');
      await link.click();
      await page.locator('#cancel').waitFor({ state: 'visible', timeout: 10000 }).catch(() => {});
      const canCancel = await page.locator('#cancel').isVisible();
      check('an unfinished study offers a cancel button', canCancel);
      if (canCancel) {
        page.once('dialog', (d) => d.accept());
        const del = page.waitForResponse((r) => r.request().method() === 'DELETE', { timeout: 10000 }).catch(() => null);
        await page.locator('#cancel').click();
        const resp = await del;
        await page.waitForFunction(() => /canceled/.test(document.querySelector('h1')?.innerText || ''), null, { timeout: 10000 }).catch(() => {});
        const api = await (await fetch(`${BASE}/api/studies/${newId}`)).json().catch(() => ({}));
        check('cancel sends DELETE and the study is canceled', resp && resp.status() === 202 && api.status === 'canceled',
          `DELETE answered ${resp ? resp.status() : 'nothing'}, study ${newId} is ${api.status}`);
      }
    }
  }

  // A failed study offers a retry button; it sends POST .../retry, and the study runs again
  // (here it completes at once: its runs are all done, only its point had been failed).
  if (RETRY_STUDY) {
    await page.goto(`${BASE}/#/study/${RETRY_STUDY}`);
    // A loaded 2-core machine (the suite at -j2 beside the daemon) has taken more than 30 s here.
    await page.locator('#retry').waitFor({ state: 'visible', timeout: 60000 }).catch(() => {});
    const canRetry = await page.locator('#retry').isVisible();
    const cancelShown = await page.locator('#cancel').isVisible();
    if (!canRetry || cancelShown) {
      // What the daemon and the page said, to tell a slow page from a study that is not failed.
      const api = await (await fetch(`${BASE}/api/studies/${RETRY_STUDY}`)).json().catch(() => ({}));
      const heading = await page.locator('h1').innerText().catch(() => '');
      await page.screenshot({ path: path.join(ART, 'retry.png'), fullPage: true }).catch(() => {});
      check('a failed study offers a retry button and no cancel button', false,
        `API: status ${api.status}, points_failed ${api.progress?.points_failed}; page: '${heading}', retry ${canRetry ? 'shown' : 'hidden'}, cancel ${cancelShown ? 'shown' : 'hidden'} (retry.png)`);
    } else {
      check('a failed study offers a retry button and no cancel button', true);
    }
    if (canRetry) {
      const post = page.waitForResponse((r) => r.request().method() === 'POST' && /\/retry$/.test(r.url()), { timeout: 10000 }).catch(() => null);
      await page.locator('#retry').click();
      const resp = await post;
      const body = resp ? await resp.json().catch(() => ({})) : {};
      check('retry sends POST /api/studies/{id}/retry and says what it did',
        resp && resp.status() === 200 && body?.retried?.points_reopened === 1,
        `POST answered ${resp ? resp.status() : 'nothing'}: ${JSON.stringify(body?.retried ?? null)}`);
      // Said once the daemon answered; the page polls every 3 s, and it must still be shown after a poll.
      await page.waitForFunction(() => /Retried: /.test(document.querySelector('.error-box')?.innerText || ''), null, { timeout: 10000 }).catch(() => {});
      await page.waitForTimeout(4000);
      const said = await page.locator('.error-box').innerText().catch(() => '');
      check('the page says what the retry did, and still does after its next poll', /Retried: \d+ failed run/.test(said), `it shows '${said}'`);
      await page.waitForFunction(() => /complete/.test(document.querySelector('h1')?.innerText || ''), null, { timeout: 20000 }).catch(() => {});
      const api = await (await fetch(`${BASE}/api/studies/${RETRY_STUDY}`)).json().catch(() => ({}));
      const hidden = !(await page.locator('#retry').isVisible());
      check('the retried study completes and the button goes', api.status === 'complete' && hidden,
        `study ${RETRY_STUDY} is ${api.status}, button ${hidden ? 'hidden' : 'shown'}`);
    }
  }

  // ---- the list a page at a time ----
  // Pages of one study (#/?page=1), newest first: the newest, then the next older on demand,
  // with limit= and order=desc or before= (the list is never asked for whole, nor oldest first).
  const all = await (await fetch(`${BASE}/api/studies`)).json().catch(() => ({}));
  const allIds = Array.isArray(all.studies) ? all.studies.map((s) => s.id).sort((a, b) => b - a) : [];
  const total = allIds.length;
  if (total >= 2) {
    const t1 = Date.now();
    await page.goto(`${BASE}/#/?page=1`);
    await page.locator('#studies tr.study-row').first().waitFor({ state: 'visible' }).catch(() => {});
    await page.waitForTimeout(300);
    const first = await page.locator('#studies tr.study-row').count();
    const firstId = await page.locator('#studies tr.study-row').first().getAttribute('data-id').catch(() => null);
    const moreShown = await page.locator('#load-more').isVisible();
    check('the list shows its first page, the newest study, and offers older ones',
      first === 1 && Number(firstId) === allIds[0] && moreShown, `${first} rows of ${total}, first #${firstId} (newest #${allIds[0]}), load more ${moreShown}`);
    await page.locator('#load-more').click().catch(() => {});
    await page.waitForFunction((n) => document.querySelectorAll('#studies tr.study-row').length >= n, 2, { timeout: 10000 }).catch(() => {});
    const second = await page.locator('#studies tr.study-row').count();
    const ids = await page.locator('#studies tr.study-row').evaluateAll((rows) => rows.map((r) => Number(r.dataset.id)));
    check('load more appends the next older page, newest first', second === 2 && ids[0] === allIds[0] && ids[1] === allIds[1], `${second} rows: ${ids.join(',')} (the store's newest: ${allIds.slice(0, 2).join(',')})`);
    const listCalls = requests.filter((r) => r.at >= t1 && new URL(r.url).pathname === '/api/studies').map((r) => new URL(r.url).search);
    check('the list asks for pages newest first (limit= with order=desc or before=), never for every study',
      listCalls.length >= 2 && listCalls.every((q) => /limit=1(&|$)/.test(q) && (/order=desc(&|$)/.test(q) || /before=\d+/.test(q)) && !/after=/.test(q)) &&
        listCalls.some((q) => new RegExp(`before=${allIds[0]}(&|$)`).test(q)),
      [...new Set(listCalls)].join(' '));
    await page.screenshot({ path: path.join(ART, 'list-pages.png'), fullPage: true });
  } else {
    console.log(`SKIP the paged list: ${total} studies (it needs --good-spec's second one)`);
  }

  check('no page errors', pageErrors.length === 0, pageErrors.slice(0, 5).join(' | '));
  check('no failed requests', badResponses.length === 0, badResponses.slice(0, 5).join(' | '));
  exitCode = failed ? 1 : 0;
} catch (err) {
  check('test ran to the end', false, err.stack || String(err));
} finally {
  await context.close().catch(() => {});
  fs.rmSync(profile, { recursive: true, force: true });
}
console.log(`web e2e: ${passed} passed, ${failed} failed`);
console.log(`screenshots in ${ART}`);
process.exit(failed ? 1 : exitCode);
