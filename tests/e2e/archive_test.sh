#!/usr/bin/env bash
# End-to-end test of store archives: the smoke study is run by a daemon, exported with
# `wetsweep export --archive`, imported into empty stores (with `wetsweep import`, and with
# POST /api/import into a daemon's store); then `wetsweep report` gives the same report.md and
# fits.json (apart from its own time, command line and database path), `status --json` the
# same study and points, and GET /api/studies/1/fit and /points the same answers. The smoke
# spec submitted again to the imported store completes without a single run started. A
# truncated archive is refused by both, naming the problem, and changes nothing. A continuation
# (export --after) of an unchanged store holds no run; imported where its base is not, it is
# refused by both, naming the base; on its base it adds nothing.
# usage: archive_test.sh WETSWEEP_BINARY SOURCE_DIR
set -uo pipefail
BIN=$(readlink -f "$1")
SRC=$2
T=$(mktemp -d /tmp/wetsweep-archive-test.XXXXXX)
DPID=
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
jqe() { jq -e "$@" >/dev/null; }
serve() {  # serve DB [ARGS...]: a daemon in the background, its API on a free port ($PORT)
  local db=$1; shift
  PORT=$(free_port)
  "$BIN" serve --db "$db" --workers 2 --port "$PORT" --web "$T" "$@" >>"$T/daemon.log" 2>&1 &
  DPID=$!
  wait_for 30 curl -sf -o /dev/null -H "Authorization: Bearer ${TOKEN:-}" "http://127.0.0.1:$PORT/healthz"
}
stop() {
  kill "$DPID" 2>/dev/null
  for _ in $(seq 50); do kill -0 "$DPID" 2>/dev/null || break; sleep 0.1; done
  kill -9 "$DPID" 2>/dev/null
  wait "$DPID" 2>/dev/null
  DPID=
}
get() { curl -s -H "Authorization: Bearer ${TOKEN:-}" "http://127.0.0.1:$PORT$1"; }

# ---- a finished smoke study in store A, and the API's answers about it
A=$T/a.db
"$BIN" submit "$SRC/studies/smoke.json" --db "$A" >/dev/null || fail "submit"
serve "$A" || fail "daemon on A did not answer"
is_complete() { [ "$(sqlite3 -readonly "$A" "SELECT status FROM studies WHERE id=1" 2>/dev/null)" = complete ]; }
if wait_for 300 is_complete; then pass "smoke study complete"; else fail "smoke study did not complete"; tail -20 "$T/daemon.log"; fi
get /api/studies/1/fit | jq -S . >"$T/fit-a.json"
get /api/studies/1/points | jq -S . >"$T/points-a.json"
stop
check "A's fit answered" jqe '.models | length > 0' "$T/fit-a.json"

# ---- export
AR=$T/smoke.wsa
"$BIN" export --archive "$AR" --db "$A" >"$T/export.json" 2>"$T/err.txt"
check "export exits 0 ($(head -2 "$T/err.txt"))" test $? = 0
check "export names its counts" jqe '.studies == 1 and .points == 2 and .runs_done > 0' "$T/export.json"
check "archive starts with its magic" test "$(head -c 12 "$AR" | od -An -tx1 | tr -d ' \n')" = 89575357504152430d0a1a0a
"$BIN" export --archive "$T/again.wsa" 1 --db "$A" >/dev/null
check "the same store exports to the same bytes" cmp -s "$AR" "$T/again.wsa"
echo "archive of the smoke study: $(stat -c %s "$AR") bytes"
CONT=$T/cont.wsa
"$BIN" export --archive "$CONT" --after "$AR" --db "$A" >"$T/export-cont.json" 2>"$T/err.txt"
check "export --after exits 0 ($(head -2 "$T/err.txt"))" test $? = 0
check "a continuation of an unchanged store holds no run: all are in its base" \
  jqe --argjson n "$(jq .runs_done "$T/export.json")" '.runs_done == 0 and .runs_in_base == $n' "$T/export-cont.json"
echo "its continuation: $(stat -c %s "$CONT") bytes"
"$BIN" export --archive "$T/x.wsa" --after "$T/missing.wsa" --db "$A" 2>"$T/err.txt"
check "a missing base is named (rc $?)" grep -q "missing.wsa" "$T/err.txt"
"$BIN" export --archive "$T/x.wsa" --after "$A" --db "$A" 2>"$T/err.txt"
check "a store given as a base is named" grep -q "the base archive a.db: not a wetsweep archive" "$T/err.txt"
check "no file written for a refused export" test ! -e "$T/x.wsa"
"$BIN" import "$CONT" --db "$T/nobase.db" 2>"$T/err.txt"
rc=$?
check "a continuation without its base is refused (rc $rc)" test $rc = 2
check "the refusal names the base to import first" grep -q "continues smoke.wsa.*import that first" "$T/err.txt"

# ---- import into an empty store with the CLI: the same report, the same study
B=$T/b.db
"$BIN" import "$AR" --db "$B" >"$T/import.json" 2>"$T/err.txt"
check "import exits 0 ($(head -2 "$T/err.txt"))" test $? = 0
check "import counts" jqe '.studies_added == 1 and .points_added == 2 and .runs_added > 0 and .runs_skipped == 0' "$T/import.json"
"$BIN" import "$AR" --db "$B" >"$T/import2.json"
check "import twice adds nothing" jqe '.studies_added == 0 and .runs_added == 0 and .studies_matched == 1' "$T/import2.json"
"$BIN" report 1 --out "$T/rep-a" --db "$A" >/dev/null 2>&1
"$BIN" report 1 --out "$T/rep-b" --db "$B" >/dev/null 2>&1
check "reports written" test -s "$T/rep-a/report.md" -a -s "$T/rep-b/report.md"
if diff <(report_body "$T/rep-a/report.md") <(report_body "$T/rep-b/report.md") >"$T/report.diff"; then
  pass "same report.md"
else
  fail "report.md differs:"; head -20 "$T/report.diff"
fi
for f in "$T"/rep-a/*.json "$T"/rep-a/*.csv; do
  name=$(basename "$f")
  check "same $name" cmp -s "$f" "$T/rep-b/$name"
done
check "same status --json" cmp -s <("$BIN" status 1 --json --db "$A") <("$BIN" status 1 --json --db "$B")
rows() { sqlite3 -readonly "$1" "SELECT * FROM studies; SELECT * FROM points; SELECT * FROM runs; SELECT * FROM point_runs" | sha256sum; }
before=$(rows "$B")
"$BIN" import "$CONT" --db "$B" >"$T/import-cont.json" 2>"$T/err.txt"
check "the continuation on its base: every run found, none added" \
  jqe --argjson n "$(jq .runs_done "$T/export.json")" '.runs_from_base == $n and .runs_added == 0 and .points_updated == 0' "$T/import-cont.json"
check "and the rows are as they were" test "$(rows "$B")" = "$before"

# ---- a chain in one call: the base and its continuation, as the two calls above gave them
"$BIN" import "$AR" "$CONT" --db "$T/chain.db" >"$T/import-chain.json" 2>"$T/err.txt"
check "import of a chain exits 0 ($(head -2 "$T/err.txt"))" test $? = 0
check "one line of counts per archive, in order" test "$(jq -r .archive "$T/import-chain.json" | paste -sd' ')" = "$AR $CONT"
check "the chain's counts are those of the separate calls" \
  test "$(jq -c 'del(.archive)' "$T/import-chain.json" | paste -sd' ')" = "$(cat "$T/import.json" "$T/import-cont.json" | jq -c 'del(.archive)' | paste -sd' ')"
check "the chain's store says the same (status --json)" cmp -s <("$BIN" status 1 --json --db "$T/chain.db") <("$BIN" status 1 --json --db "$B")
printf 'not an archive' >"$T/junk.wsa"
"$BIN" import "$AR" "$T/junk.wsa" --db "$T/chain2.db" 2>"$T/err.txt"
rc=$?
check "a bad file anywhere in the chain refuses the whole call (rc $rc)" test $rc = 2
check "the refusal names that file" grep -q "archive $T/junk.wsa refused" "$T/err.txt"
check "and no store was made, not even for the good archive before it" test ! -e "$T/chain2.db"
"$BIN" import "$CONT" "$AR" --db "$T/chain3.db" 2>"$T/err.txt"
check "a continuation before its base in the chain is refused, naming the base" grep -q "continues smoke.wsa.*import that first" "$T/err.txt"

# ---- import through the API into a daemon's empty store: the same fit and points
C=$T/c.db
export TOKEN=archive-test-token
serve "$C" --token "$TOKEN" || fail "daemon on C did not answer"
code=$(curl -s -o "$T/post-nobase.json" -w '%{http_code}' -X POST -H "Authorization: Bearer $TOKEN" \
  -H 'Content-Type: application/octet-stream' --data-binary @"$CONT" "http://127.0.0.1:$PORT/api/import")
check "POST /api/import of a continuation before its base: 409 needs_base_archive ($code)" \
  jqe '.error.code == "needs_base_archive" and (.error.message | test("smoke.wsa"))' "$T/post-nobase.json"
check "... with status 409" test "$code" = 409
code=$(curl -s -o "$T/post.json" -w '%{http_code}' -X POST -H "Authorization: Bearer $TOKEN" \
  -H 'Content-Type: application/octet-stream' --data-binary @"$AR" "http://127.0.0.1:$PORT/api/import")
check "POST /api/import 200 ($code: $(head -c 300 "$T/post.json"))" test "$code" = 200
code=$(curl -s -o "$T/post-cont.json" -w '%{http_code}' -X POST -H "Authorization: Bearer $TOKEN" \
  -H 'Content-Type: application/octet-stream' --data-binary @"$CONT" "http://127.0.0.1:$PORT/api/import")
check "POST /api/import of the continuation on its base: 200, runs from the base ($code)" \
  jqe --argjson n "$(jq .runs_done "$T/export.json")" '.runs.from_base == $n and .runs.added == 0' "$T/post-cont.json"
check "POST /api/import counts" jqe '.studies.added == 1 and .points.added == 2 and .runs.added > 0' "$T/post.json"
code=$(curl -s -o /dev/null -w '%{http_code}' -X POST -H 'Content-Type: application/octet-stream' \
  --data-binary @"$AR" "http://127.0.0.1:$PORT/api/import")
check "POST /api/import without the token: 401 ($code)" test "$code" = 401
head -c 500 "$AR" >"$T/cut.wsa"
code=$(curl -s -o "$T/post-cut.json" -w '%{http_code}' -X POST -H "Authorization: Bearer $TOKEN" \
  -H 'Content-Type: application/octet-stream' --data-binary @"$T/cut.wsa" "http://127.0.0.1:$PORT/api/import")
check "truncated archive: 422 damaged_archive ($code)" jqe '.error.code == "damaged_archive"' "$T/post-cut.json"
get /api/studies/1/fit | jq -S . >"$T/fit-c.json"
get /api/studies/1/points | jq -S . >"$T/points-c.json"
check "same GET /api/studies/1/fit" cmp -s "$T/fit-a.json" "$T/fit-c.json"
check "same GET /api/studies/1/points" cmp -s "$T/points-a.json" "$T/points-c.json"
stop
unset TOKEN

# ---- the smoke spec again, in the imported store: every run it wants is there
"$BIN" submit "$SRC/studies/smoke.json" --db "$B" >/dev/null
serve "$B" || fail "daemon on B did not answer"
is_complete2() { [ "$(sqlite3 -readonly "$B" "SELECT status FROM studies WHERE id=2" 2>/dev/null)" = complete ]; }
if wait_for 120 is_complete2; then pass "resubmitted study complete"; else fail "resubmitted study did not complete"; fi
stop
check "no run started in the imported store" test "$(sqlite3 -readonly "$B" "SELECT count(*) FROM events WHERE kind='run_started'")" = 0
check "the same F_ex" test "$(sqlite3 -readonly "$B" "SELECT group_concat(F_ex) FROM (SELECT F_ex FROM points WHERE study_id=1 ORDER BY idx)")" = \
  "$(sqlite3 -readonly "$B" "SELECT group_concat(F_ex) FROM (SELECT F_ex FROM points WHERE study_id=2 ORDER BY idx)")"

# ---- refusals by the CLI: named, nothing changed, no store created
before=$(sqlite3 -readonly "$B" .dump | sha256sum)
"$BIN" import "$T/cut.wsa" --db "$B" 2>"$T/err.txt"
rc=$?
check "truncated archive refused (rc $rc)" test $rc = 2
check "message says truncated" grep -q "truncated" "$T/err.txt"
check "store B unchanged" test "$(sqlite3 -readonly "$B" .dump | sha256sum)" = "$before"
"$BIN" import "$T/cut.wsa" --db "$T/new.db" 2>/dev/null
check "no store created for a refused archive" test ! -e "$T/new.db"
"$BIN" import "$A" --db "$T/new.db" 2>"$T/err.txt"
check "a store given as an archive is named" grep -q "SQLite database" "$T/err.txt"

echo "$fails failed"
[ "$fails" = 0 ]
