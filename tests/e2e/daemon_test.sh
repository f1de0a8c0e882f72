#!/usr/bin/env bash
# End-to-end test of the daemon: a study survives kill -9 of the daemon (twice, at different
# moments) and of a child, completes, runs no finished run twice, and ends with exactly the
# F_ex values of an uninterrupted daemon. Also: bad specs store nothing, a corrupt or foreign
# database is refused untouched, a second daemon on the same store is refused, cancel works.
# usage: daemon_test.sh WETSWEEP_BINARY SOURCE_DIR
set -uo pipefail
BIN=$1
SRC=$2
T=$(mktemp -d /tmp/wetsweep-daemon-test.XXXXXX)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

SPEC=$SRC/studies/smoke.json
q() { sqlite3 -readonly "$1" "$2"; }

start_daemon() {  # db log -> sets DPID
  "$BIN" serve --db "$1" --workers 2 --port 0 --checkpoint-every 0.05 --web "$T" >>"$2" 2>&1 &
  DPID=$!
  PIDS+=("$DPID")
}

study_status() { q "$1" "SELECT status FROM studies WHERE id=1" 2>/dev/null; }
is_complete() { [ "$(study_status "$1")" = complete ]; }
runs_done_at_least() { [ "$(q "$1" "SELECT count(*) FROM runs WHERE status='done'" 2>/dev/null || echo 0)" -ge "$2" ]; }

# ---- the uninterrupted reference ----
A=$T/a.db
"$BIN" submit "$SPEC" --db "$A" >/dev/null || fail "submit to a new database"
start_daemon "$A" "$T/a.log"
if wait_for 240 is_complete "$A"; then pass "uninterrupted study complete"; else fail "uninterrupted study did not complete"; tail -20 "$T/a.log"; fi
kill -9 "$DPID" 2>/dev/null
wait "$DPID" 2>/dev/null

# ---- the interrupted one ----
B=$T/b.db
"$BIN" submit "$SPEC" --db "$B" >/dev/null
start_daemon "$B" "$T/b.log"
# A kill is useful when a run in flight has a checkpoint to be resumed from.
running_with_checkpoint() {
  local d
  for d in $(q "$B" "SELECT dir FROM runs WHERE status='running'"); do [ -s "$d/checkpoint.bin" ] && return 0; done
  return 1
}
wait_for 120 runs_done_at_least "$B" 2 || fail "no run finished before the first kill"
wait_for 30 running_with_checkpoint || true
kill -9 "$DPID"; wait "$DPID" 2>/dev/null
pass "daemon killed (1) after $(q "$B" "SELECT count(*) FROM runs WHERE status='done'") runs"
start_daemon "$B" "$T/b.log"
# Kill one child mid-run: the daemon must see it killed and retry it from its checkpoint. A
# smoke run lasts about half a second, so a kill can come too late (the child has finished):
# try again with the next child until the daemon has recorded one killed run.
child_running() { pgrep -P "$DPID" >/dev/null; }
killed_seen() { [ "$(q "$B" "SELECT count(*) FROM events WHERE kind='run_requeued' AND message LIKE 'killed%'")" -ge 1 ]; }
# Runs of the current engine and criterion can be shorter than 0.2 s, so the kill comes 0.05 s
# after the child appears, and there are as many attempts as the study has runs left.
for attempt in $(seq 1 20); do
  wait_for 60 child_running || break
  sleep 0.05
  CH=$(pgrep -P "$DPID" | head -1)
  [ -n "$CH" ] && kill -9 "$CH" 2>/dev/null
  if wait_for 3 killed_seen; then pass "child $CH killed (attempt $attempt)"; break; fi
done
n_done=$(q "$B" "SELECT count(*) FROM runs WHERE status='done'")
wait_for 120 runs_done_at_least "$B" $((n_done + 3)) || true
wait_for 30 running_with_checkpoint || true
kill -9 "$DPID"; wait "$DPID" 2>/dev/null
pass "daemon killed (2) after $(q "$B" "SELECT count(*) FROM runs WHERE status='done'") runs"
start_daemon "$B" "$T/b.log"
if wait_for 300 is_complete "$B"; then pass "interrupted study complete"; else fail "interrupted study did not complete"; tail -30 "$T/b.log"; fi

# Same F_ex at every point, to the last digit.
ra=$(q "$A" "SELECT idx, quote(F_ex), quote(lo), quote(hi), runs, status FROM points ORDER BY idx")
rb=$(q "$B" "SELECT idx, quote(F_ex), quote(lo), quote(hi), runs, status FROM points ORDER BY idx")
if [ -n "$ra" ] && [ "$ra" = "$rb" ]; then pass "same F_ex as the uninterrupted daemon: $(echo $rb)"; else fail "F_ex differ: A=[$ra] B=[$rb]"; fi
# No finished run was run again: nothing started after a run was done but a continuation to a
# longer horizon (run_continued in between), one 'done' per run and horizon.
again=$(q "$B" "SELECT count(*) FROM events s JOIN events d ON d.run_id=s.run_id AND d.kind='run_done' AND s.kind='run_started' AND s.id > d.id
                WHERE NOT EXISTS (SELECT 1 FROM events c WHERE c.run_id=s.run_id AND c.kind='run_continued' AND c.id > d.id AND c.id < s.id)")
twice=$(q "$B" "SELECT count(*) FROM (SELECT run_id FROM events WHERE kind='run_done' GROUP BY run_id
                HAVING count(*) > 1 + (SELECT count(*) FROM events c WHERE c.run_id=events.run_id AND c.kind='run_continued'))")
[ "$again" = 0 ] && [ "$twice" = 0 ] && pass "no finished run ran twice" || fail "finished runs restarted: $again, recorded twice: $twice"
retried=$(q "$B" "SELECT count(*) FROM events WHERE kind='run_requeued'")
[ "$retried" -ge 1 ] && pass "in-flight runs were requeued and resumed ($retried)" || fail "no run was requeued"
resumed=$(grep -c "resumed from its checkpoint" "$T/b.log")
[ "$resumed" -ge 1 ] && pass "runs resumed from checkpoints ($resumed)" || fail "no run resumed from a checkpoint"
killed=$(q "$B" "SELECT count(*) FROM events WHERE kind='run_requeued' AND message LIKE 'killed%'")
[ "$killed" -ge 1 ] && pass "the killed child was retried" || fail "the killed child was not seen as killed"

# Every stored run, killed and resumed ones too, judged again from its stored series: the same
# primary verdict at the same time (the series kept whole across resumes, and the columns a
# criterion reads kept with it).
"$BIN" judge --db "$B" >"$T/judge.jsonl" 2>"$T/judge.err"; rc=$?
nj=$(wc -l <"$T/judge.jsonl"); nd=$(q "$B" "SELECT count(*) FROM runs WHERE status='done'")
same=$(python3 -c "
import json, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
print(sum(1 for r in rows if r['now']['primary'] == r['stored']['primary']))" "$T/judge.jsonl")
[ $rc -eq 0 ] && [ "$nj" = "$nd" ] && [ "$same" = "$nd" ] && pass "every stored run judged again to its verdict ($same of $nd)" \
  || fail "judge --db: rc $rc, $nj lines for $nd done runs, $same the same; $(head -3 "$T/judge.err")"

# ---- a second daemon on the same store is refused ----
start_daemon "$B" "$T/b2.log"
first=$DPID
sleep 0.5
"$BIN" serve --db "$B" --port 0 >"$T/second.log" 2>&1
rc=$?
[ $rc -ne 0 ] && grep -q "another wetsweep daemon" "$T/second.log" && pass "second daemon refused" || fail "second daemon not refused (rc $rc)"

# ---- an identical study is answered from the stored runs ----
n_runs=$(q "$B" "SELECT count(*) FROM runs")
"$BIN" submit "$SPEC" --db "$B" >/dev/null
if wait_for 30 bash -c "[ \"\$(sqlite3 -readonly '$B' 'SELECT status FROM studies WHERE id=2')\" = complete ]"; then
  [ "$(q "$B" "SELECT count(*) FROM runs")" = "$n_runs" ] && pass "identical study complete from stored runs, none recomputed" \
    || fail "identical study made new runs"
  [ "$(q "$B" "SELECT group_concat(quote(F_ex)) FROM points WHERE study_id=2")" = "$(q "$B" "SELECT group_concat(quote(F_ex)) FROM points WHERE study_id=1")" ] \
    && pass "identical study, identical F_ex" || fail "identical study, other F_ex"
else
  fail "identical study did not complete"
fi

# ---- cancel ----
jq '.name = "to-cancel" | .protocol.seed = 99' "$SPEC" >"$T/cancel.json"
"$BIN" submit "$T/cancel.json" --db "$B" >/dev/null
wait_for 30 bash -c "[ \"\$(sqlite3 -readonly '$B' \"SELECT count(*) FROM runs r JOIN point_runs pr ON pr.run_id=r.id JOIN points p ON p.id=pr.point_id WHERE p.study_id=3 AND r.status='running'\")\" -ge 1 ]" || true
out=$("$BIN" cancel 3 --db "$B")
echo "$out" | grep -q '"canceled"' && pass "cancel: $out" || fail "cancel said: $out"
out2=$("$BIN" cancel 3 --db "$B")
[ "$out" = "$out2" ] && pass "cancel is idempotent" || fail "second cancel said: $out2"
sleep 1
[ "$(q "$B" "SELECT count(*) FROM runs r JOIN point_runs pr ON pr.run_id=r.id JOIN points p ON p.id=pr.point_id WHERE p.study_id=3 AND r.status='running'")" = 0 ] \
  && pass "canceled study's runs stopped" || fail "canceled study still runs"
[ "$(study_status "$B")" = complete ] && pass "the other study is untouched" || fail "study 1 changed"
kill -9 "$first" 2>/dev/null

# ---- bad specs store nothing ----
n0=$(q "$B" "SELECT count(*) FROM studies")
echo '{"name": "x", "grid": {"L": 6, "h": -1}, "bogus": 1}' >"$T/bad.json"
"$BIN" submit "$T/bad.json" --db "$B" 2>"$T/bad.err"
rc=$?
[ $rc -eq 2 ] && grep -q "bogus" "$T/bad.err" && grep -q "h" "$T/bad.err" && pass "bad spec refused: $(head -2 "$T/bad.err" | tr '\n' ' ')" \
  || fail "bad spec: rc $rc, $(cat "$T/bad.err")"
echo '{"name": ' >"$T/broken.json"
"$BIN" submit "$T/broken.json" --db "$B" 2>"$T/broken.err"
[ $? -eq 2 ] && grep -qi "json" "$T/broken.err" && pass "malformed spec refused" || fail "malformed spec: $(cat "$T/broken.err")"
echo '{"name": "big", "grid": {"L": [6, 7, 8], "h": [2, 3]}}' >"$T/big.json"
"$BIN" submit "$T/big.json" --db "$B" --max-points 5 2>"$T/big.err"
[ $? -eq 2 ] && grep -q "6 points" "$T/big.err" && grep -q "limit of 5" "$T/big.err" && pass "grid above --max-points refused" \
  || fail "big grid: $(cat "$T/big.err")"
[ "$(q "$B" "SELECT count(*) FROM studies")" = "$n0" ] && pass "nothing stored for bad specs" || fail "bad specs stored something"

# ---- corrupt and foreign databases are refused, untouched ----
head -c 8192 /dev/urandom >"$T/corrupt.db"
sum0=$(sha256sum <"$T/corrupt.db")
"$BIN" status --db "$T/corrupt.db" 2>"$T/c1.err"; rc1=$?
timeout 10 "$BIN" serve --db "$T/corrupt.db" --port 0 2>"$T/c2.err"; rc2=$?
[ $rc1 -ne 0 ] && [ $rc2 -eq 1 ] && grep -q "corrupt.db" "$T/c2.err" && [ "$(sha256sum <"$T/corrupt.db")" = "$sum0" ] \
  && pass "corrupt database refused untouched: $(cat "$T/c2.err")" || fail "corrupt database: rc $rc1/$rc2 $(cat "$T/c1.err" "$T/c2.err")"
sqlite3 "$T/foreign.db" "CREATE TABLE accounts(id INTEGER); INSERT INTO accounts VALUES(1);"
sum0=$(sha256sum <"$T/foreign.db")
timeout 10 "$BIN" serve --db "$T/foreign.db" --port 0 2>"$T/f.err"; rc=$?
"$BIN" submit "$SPEC" --db "$T/foreign.db" 2>>"$T/f.err"; rc3=$?
[ $rc -eq 1 ] && [ $rc3 -eq 1 ] && grep -q "another application" "$T/f.err" && [ "$(sha256sum <"$T/foreign.db")" = "$sum0" ] \
  && pass "foreign database refused untouched" || fail "foreign database: rc $rc/$rc3 $(cat "$T/f.err")"

if [ $fails -eq 0 ]; then echo "daemon test: all passed"; exit 0; fi
echo "daemon test: $fails failed"
exit 1
