// Unit tests of the page's address (web/src/route.js): `node --test tests/web/` (ctest web_unit).
import { test } from 'node:test';
import assert from 'node:assert/strict';
import { parseHash, studyHash } from '../../web/src/route.js';

test('a hash names its view, its id and its query', () => {
  const r = parseHash('#/study/12?point=5&runs=7,8');
  assert.deepEqual(r.parts, ['study', '12']);
  assert.equal(r.query.get('point'), '5');
  assert.equal(r.query.get('runs'), '7,8');
  assert.deepEqual(parseHash('').parts, []);
  assert.deepEqual(parseHash('#/submit').parts, ['submit']);
});

test('a study view writes its own hash with its choices', () => {
  const q = new URLSearchParams({ point: '4' });
  assert.equal(studyHash('#/study/3', 3, q), '#/study/3?point=4');
  assert.equal(studyHash('#/study/3?point=1', '3', new URLSearchParams()), '#/study/3');
});

test('a study view leaves alone an address that already names another view', () => {
  // The race the browser test met: study 3's fetch resolved after the address had become
  // study 2's; writing '#/study/3?point=…' then kept the page on study 3 for good.
  const q = new URLSearchParams({ point: '9' });
  assert.equal(studyHash('#/study/2', 3, q), null);
  assert.equal(studyHash('#/study/31', 3, q), null);
  assert.equal(studyHash('#/submit', 3, q), null);
  assert.equal(studyHash('', 3, q), null);
});
