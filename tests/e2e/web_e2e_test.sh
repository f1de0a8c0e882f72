#!/usr/bin/env bash
# End-to-end test of the web dashboard in a real browser, against a real daemon:
#   bash tests/e2e/web_e2e_test.sh SOURCE_DIR BUILD_DIR
# Builds web/dist (web/build.sh) when it is missing or older than its sources, starts
# `wetsweep serve` on a free loopback port with a fresh database and 2 workers, submits a
# small study (studies/smoke.json's protocol on a 2 x 2 grid of h and E_cb, so that the master
# collapse has a prediction at every point), waits until it is complete, then runs tests/web/e2e.mjs
# in headless Chromium (Debian's /usr/bin/chromium via playwright-core). Screenshots go to
# BUILD_DIR/web-artifacts/ (list, study, sections, collapse, runs, submit-error .png); the
# daemon's log too. A second study, failed in SQL, is retried with the page's button.
set -euo pipefail

SRC=$(cd "${1:?usage: web_e2e_test.sh SOURCE_DIR BUILD_DIR}" && pwd)
BUILD=$(cd "${2:?usage: web_e2e_test.sh SOURCE_DIR BUILD_DIR}" && pwd)
BIN="$BUILD/wetsweep"
WEB="$SRC/web"
ART="$BUILD/web-artifacts"
CHROMIUM=${CHROMIUM:-/usr/bin/chromium}
STUDY_TIMEOUT=${WEB_E2E_STUDY_TIMEOUT:-240}  # the study takes about 90 s on 2 idle cores

say() { echo "web_e2e: $*"; }
fail() { echo "web_e2e: FAIL: $*" >&2; exit 1; }

for tool in node npm curl jq python3 sqlite3; do
  command -v "$tool" >/dev/null 2>&1 || fail "$tool is not installed (bash scripts/setup.sh installs it)"
done
[ -x "$CHROMIUM" ] || fail "no Chromium at $CHROMIUM (bash scripts/setup.sh installs Debian's chromium)"
[ -x "$BIN" ] || fail "no daemon binary at $BIN (build first)"

# ---- the web build, when missing or stale ----
newest_source=$(find "$WEB/src" "$WEB/index.html" "$WEB/package.json" "$WEB/package-lock.json" \
  "$WEB/vite.config.js" "$WEB/build.sh" "$SRC/studies" -maxdepth 2 -type f -printf '%T@\n' 2>/dev/null |
  sort -n | tail -1)
built=$(stat -c '%Y' "$WEB/dist/index.html" 2>/dev/null || echo 0)
if [ ! -f "$WEB/dist/index.html" ] || [ ! -d "$WEB/node_modules/playwright-core" ] ||
   [ "${newest_source%.*}" -gt "$built" ]; then
  say "building the web page (web/build.sh)"
  bash "$WEB/build.sh"
else
  say "web/dist is up to date"
fi
[ -f "$WEB/dist/index.html" ] || fail "web/build.sh left no web/dist/index.html"

# ---- a daemon on a free loopback port, with a fresh database ----
TMP=$(mktemp -d "${TMPDIR:-/tmp}/wetsweep-web-e2e.XXXXXX")
rm -rf "$ART"
mkdir -p "$ART"
DAEMON_PID=""
cleanup() {
  if [ -n "$DAEMON_PID" ] && kill -0 "$DAEMON_PID" 2>/dev/null; then
    kill -TERM "$DAEMON_PID" 2>/dev/null || true
    for _ in $(seq 1 50); do kill -0 "$DAEMON_PID" 2>/dev/null || break; sleep 0.1; done
    kill -KILL "$DAEMON_PID" 2>/dev/null || true
    wait "$DAEMON_PID" 2>/dev/null || true
  fi
  [ -f "$TMP/daemon.log" ] && cp "$TMP/daemon.log" "$ART/daemon.log" 2>/dev/null || true
  rm -rf "$TMP"
}
trap cleanup EXIT

PORT=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1]); s.close()')
B="http://127.0.0.1:$PORT"
say "starting the daemon on $B"
"$BIN" serve --db "$TMP/db.sqlite" --port "$PORT" --web "$WEB/dist" --workers 2 >"$TMP/daemon.log" 2>&1 &
DAEMON_PID=$!
up=0
for _ in $(seq 1 300); do
  if curl -sf "$B/healthz" >/dev/null 2>&1; then up=1; break; fi
  kill -0 "$DAEMON_PID" 2>/dev/null || break
  sleep 0.1
done
if [ "$up" != 1 ]; then
  tail -20 "$TMP/daemon.log" >&2 || true
  fail "the daemon did not answer /healthz within 30 s"
fi

# ---- a small study, run to the end ----
# The smoke spec (two points, h = 2 and 3, L = 6) with a second E_cb: four points, enough for
# the master model's three constants, sections along h and along E_cb. About a minute.
SPEC="$SRC/studies/smoke.json"
[ -f "$SPEC" ] || fail "no $SPEC"
jq '.name = "web-e2e" | .grid.E_cb = [0.375, 0.5]' "$SPEC" >"$TMP/study.json"
code=$(curl -s -o "$TMP/submit.json" -w '%{http_code}' -X POST "$B/api/studies" \
  -H 'Content-Type: application/json' --data-binary @"$TMP/study.json")
[ "$code" = 201 ] || { cat "$TMP/submit.json" >&2; fail "POST /api/studies answered $code"; }
ID=$(jq -r '.id' "$TMP/submit.json")
say "submitted study $ID ($(jq -r '.points_total // "?"' "$TMP/submit.json") points); waiting for it (up to ${STUDY_TIMEOUT} s)"
status=""
start=$(date +%s)
while :; do
  status=$(curl -sf "$B/api/studies/$ID" | jq -r '.status' || echo "?")
  case "$status" in complete) break ;; failed|canceled) break ;; esac
  kill -0 "$DAEMON_PID" 2>/dev/null || { tail -20 "$TMP/daemon.log" >&2; fail "the daemon died"; }
  [ $(( $(date +%s) - start )) -lt "$STUDY_TIMEOUT" ] || break
  sleep 1
done
elapsed=$(( $(date +%s) - start ))
if [ "$status" != complete ]; then
  curl -s "$B/api/studies/$ID" | jq -c '{status, message, progress}' >&2 || true
  tail -30 "$TMP/daemon.log" >&2 || true
  fail "study $ID is '$status' after ${elapsed} s, not complete"
fi
say "study $ID complete in ${elapsed} s"

# A spec the daemon must refuse with field errors: the smoke spec with a bad priority.
jq '.priority = 0 | .name = "bad spec of the web e2e test"' "$SPEC" >"$TMP/bad.json"
# And one it accepts, whose runs are new (another seed), for the page to cancel.
jq '.name = "web e2e to be canceled" | .protocol.seed = ((.protocol.seed // 1) + 1000)' "$SPEC" >"$TMP/good.json"

# A failed study for the page's retry button: one of the study's points again (its runs are
# shared, so it completes at once), then failed in SQL as a lost node would leave it.
jq '.name = "web e2e retried" | .grid.h = 2 | .grid.E_cb = 0.375' "$SPEC" >"$TMP/retried.json"
code=$(curl -s -o "$TMP/retried_submit.json" -w '%{http_code}' -X POST "$B/api/studies" \
  -H 'Content-Type: application/json' --data-binary @"$TMP/retried.json")
[ "$code" = 201 ] || { cat "$TMP/retried_submit.json" >&2; fail "POST /api/studies (the study to retry) answered $code"; }
RID=$(jq -r '.id' "$TMP/retried_submit.json")
for _ in $(seq 1 120); do
  [ "$(curl -sf "$B/api/studies/$RID" | jq -r '.status')" = complete ] && break
  sleep 0.5
done
[ "$(curl -sf "$B/api/studies/$RID" | jq -r '.status')" = complete ] || fail "study $RID (shared runs) did not complete"
sqlite3 "$TMP/db.sqlite" "UPDATE points SET status = 'failed', stop_reason = 'run_failed', message = 'failed by the test'
  WHERE study_id = $RID; UPDATE studies SET status = 'failed', message = '1 of 1 points failed' WHERE id = $RID"

# ---- the browser ----
set +e
node "$SRC/tests/web/e2e.mjs" --base "$B" --study "$ID" --artifacts "$ART" \
  --bad-spec "$TMP/bad.json" --good-spec "$TMP/good.json" --retry-study "$RID" --web-src "$WEB" --chromium "$CHROMIUM"
rc=$?
set -e
[ "$rc" = 0 ] || fail "the browser test failed (screenshots and the daemon log in $ART)"
say "passed; screenshots in $ART"
