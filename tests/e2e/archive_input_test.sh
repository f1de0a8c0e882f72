#!/usr/bin/env bash
# Issue 29 end to end: an archive is input like any other. The hand-made archives of
# tests/fuzz/archive_regressions are refused by `wetsweep import` and by POST /api/import of a
# running daemon, naming the field; the store stays intact (integrity_check ok, nothing written)
# and the daemon up. A store already holding a value nested a million levels deep is read by the
# API and by `status --json` without a crash. A 171-byte archive announcing 512 MiB costs the
# daemon no memory. Conflicting or malformed Content-Length headers are a 400. On main f33cfa7
# the deep archives imported and the next read killed the daemon (SIGSEGV), ids 0 and 2^63 - 1
# were kept, a spec with L = -5 imported, and the 512 MiB claim took the daemon to 537 MB.
# usage: archive_input_test.sh WETSWEEP_BINARY SOURCE_DIR
set -uo pipefail
BIN=$(readlink -f "$1")
SRC=$(readlink -f "$2")
R="$SRC/tests/fuzz/archive_regressions"
T=$(mktemp -d /tmp/wetsweep-archive-input-test.XXXXXX)
DPID=
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
jqe() { jq -e "$@" >/dev/null; }
serve() {  # serve DB: a daemon in the background, its API on a free port ($PORT)
  PORT=$(free_port)
  "$BIN" serve --db "$1" --workers 1 --port "$PORT" --web "$T" >>"$T/daemon.log" 2>&1 &
  DPID=$!
  wait_for 30 curl -sf -o /dev/null "http://127.0.0.1:$PORT/healthz"
}
stop() {
  kill "$DPID" 2>/dev/null
  for _ in $(seq 50); do kill -0 "$DPID" 2>/dev/null || break; sleep 0.1; done
  kill -9 "$DPID" 2>/dev/null
  wait "$DPID" 2>/dev/null
  DPID=
}
up() { kill -0 "$DPID" 2>/dev/null && curl -sf -o /dev/null "http://127.0.0.1:$PORT/healthz"; }
post() {  # post FILE: the status of POST /api/import; the answer in $T/answer.json
  curl -s -o "$T/answer.json" -w '%{http_code}' -X POST -H 'Content-Type: application/octet-stream' \
    --data-binary @"$1" "http://127.0.0.1:$PORT/api/import"
}
code_of() { curl -s -o /dev/null -w '%{http_code}' "http://127.0.0.1:$PORT$1"; }
raw() {  # raw TEXT: the status line's code of a raw HTTP exchange
  exec 3<>"/dev/tcp/127.0.0.1/$PORT"
  printf '%b' "$1" >&3
  timeout 5 head -1 <&3 | cut -d' ' -f2
  exec 3<&-
}

# ---- the command line: each refused naming its field, the store untouched
S="$T/cli.db"
"$BIN" import "$R/good.wsa" --db "$S" >/dev/null 2>"$T/err.txt" || fail "good.wsa imports: $(cat "$T/err.txt")"
before=$(sqlite3 -readonly "$S" .dump | sha256sum)
while read -r file field; do
  "$BIN" import "$R/$file" --db "$S" >/dev/null 2>"$T/err.txt"
  rc=$?
  check "import $file refused (rc $rc)" test $rc = 2
  check "import $file names $field" grep -qF "$field" "$T/err.txt"
done <<'LIST'
deep-spec.wsa studies[0].spec_json
deep-point.wsa points[0].point_json
deep-series.wsa runs[0].series_json
version-number.wsa 'wetsweep_version'
study-id-max.wsa studies[0].id
study-id-zero.wsa studies[0].id
study-id-negative.wsa studies[0].id
run-id-max.wsa runs[0].id
spec-L-negative.wsa grid.L
point-round-text.wsa points[0].round
claims-512MiB.wsa 1000 times
LIST
check "store unchanged by the refusals" test "$(sqlite3 -readonly "$S" .dump | sha256sum)" = "$before"
check "integrity_check ok" test "$(sqlite3 -readonly "$S" 'PRAGMA integrity_check')" = ok

# ---- the API: the same refusals, the daemon up after each, nothing stored
D="$T/api.db"
serve "$D" || fail "daemon did not answer"
for f in deep-spec deep-point deep-series version-number study-id-max study-id-zero study-id-negative run-id-max \
         spec-L-negative point-round-text; do
  code=$(post "$R/$f.wsa")
  check "POST $f.wsa: 422 (got $code)" test "$code" = 422
  check "POST $f.wsa: invalid_archive naming a field" jqe '.error.code == "invalid_archive" and (.error.field | length > 0)' "$T/answer.json"
  check "daemon up after $f.wsa" up
done
code=$(post "$R/claims-512MiB.wsa")
check "POST claims-512MiB.wsa: 413 (got $code)" test "$code" = 413
hwm=$(awk '/VmHWM/ {print $2}' "/proc/$DPID/status")
echo "daemon peak memory after the 512 MiB claim: $hwm kB"
check "the 512 MiB claim cost the daemon no memory (peak $hwm kB < 200000)" test "$hwm" -lt 200000
check "nothing stored by the refusals" test "$(sqlite3 -readonly "$D" 'SELECT (SELECT count(*) FROM studies) + (SELECT count(*) FROM points) + (SELECT count(*) FROM runs)')" = 0
check "integrity_check ok (API store)" test "$(sqlite3 -readonly "$D" 'PRAGMA integrity_check')" = ok
code=$(post "$R/good.wsa")
check "POST good.wsa: 200 (got $code)" test "$code" = 200
body='{"name": "x"}'
check "two different Content-Length headers: 400" test "$(raw "POST /api/studies HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 13\r\nContent-Length: 12\r\n\r\n$body")" = 400
check "Content-Length 13abc: 400" test "$(raw "POST /api/studies HTTP/1.1\r\nHost: x\r\nContent-Type: application/json\r\nContent-Length: 13abc\r\n\r\n$body")" = 400
check "daemon up after the framing errors" up
stop

# ---- a store already holding deep values (an older store, or one edited by hand)
python3 -c 'd = "[" * 1000000 + "]" * 1000000
print(f"UPDATE runs SET series_json=\x27{d}\x27; UPDATE studies SET spec_json=\x27{d}\x27; UPDATE points SET point_json=\x27{d}\x27;")' >"$T/deep.sql"
sqlite3 "$D" <"$T/deep.sql" || fail "could not write the deep values"
serve "$D" || fail "daemon on the deep store did not answer"
pid=$(sqlite3 -readonly "$D" 'SELECT id FROM points LIMIT 1')
rid=$(sqlite3 -readonly "$D" 'SELECT id FROM runs LIMIT 1')
for path in /api/studies/1 "/api/points/$pid" "/api/runs/$rid?series=1" /api/studies /api/studies/1/points; do
  code=$(code_of "$path")
  check "GET $path on the deep store: 200 (got $code)" test "$code" = 200
  check "daemon up after GET $path" up
done
stop
"$BIN" status 1 --json --db "$D" >"$T/status.json" 2>"$T/err.txt"
rc=$?
check "status 1 --json on the deep store (rc $rc)" test $rc = 0

# ---- new studies keep small sequential ids
"$BIN" submit "$SRC/studies/quick.json" --db "$D" >/dev/null 2>"$T/err.txt" || fail "submit: $(cat "$T/err.txt")"
check "the next study is 2" test "$(sqlite3 -readonly "$D" 'SELECT group_concat(id) FROM studies')" = "1,2"

echo "$fails failed"
[ "$fails" = 0 ]
