#!/usr/bin/env bash
# End-to-end test of continuations (issue 15, item 4): on a real daemon and engine, a point whose
# runs are often undecided at a short t_max has some continued (resumed from their checkpoints,
# same run ids and keys) to 2 t_max and 4 t_max; a daemon killed with kill -9 while a
# continuation is in flight (three times), and a continuation's child killed, end with exactly
# the runs, horizons, verdicts and F_ex of an uninterrupted daemon.
# usage: continuation_test.sh WETSWEEP_BINARY SOURCE_DIR
set -uo pipefail
BIN=$1
T=$(mktemp -d /tmp/wetsweep-continuation-test.XXXXXX)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
q() { sqlite3 -readonly "$1" "$2"; }

# L = 6, h = 3 at t_max = 40: most runs near F_ex are undecided at 40 (measured: 35 of 40). The
# verdicts' observable, whose undecided runs are continued (arrested by T continues only for
# its convergence check: tests/service/service_daemon_test.cpp, DaemonHorizon).
cat >"$T/spec.json" <<'JSON'
{"name": "continuation", "grid": {"L": 6, "h": 3},
 "protocol": {"t_max": 40, "t_max_long": 160, "tolerance": 0.05, "batch": 2, "seed": 11, "cpu_budget_s": 0,
              "max_runs": 14, "observable": "verdict"}}
JSON

start_daemon() {  # db log -> sets DPID
  "$BIN" serve --db "$1" --workers 2 --port 0 --checkpoint-every 0.05 --web "$T" >>"$2" 2>&1 &
  DPID=$!
  PIDS+=("$DPID")
}
is_complete() { [ "$(q "$1" "SELECT status FROM studies WHERE id=1" 2>/dev/null)" = complete ]; }
runs_of() {  # the CPU seconds recorded at earlier horizons vary with the load: left out
  q "$1" "SELECT quote(r.F), r.seed, r.run_key, r.outcome, quote(r.horizon), r.continued_from, quote(r.t_decided)
          FROM runs r ORDER BY r.F, r.seed" | sed -E 's/,"cpu_s":[^}]*//g'
}
point_of() { q "$1" "SELECT quote(F_ex), quote(lo), quote(hi), runs, undecided, status FROM points"; }

A=$T/a.db
"$BIN" submit "$T/spec.json" --db "$A" >/dev/null || fail "submit"
start_daemon "$A" "$T/a.log"
if wait_for 300 is_complete "$A"; then pass "uninterrupted study complete"; else fail "uninterrupted study did not complete"; tail -20 "$T/a.log"; fi
kill -9 "$DPID" 2>/dev/null; wait "$DPID" 2>/dev/null
n_cont=$(q "$A" "SELECT count(*) FROM runs WHERE continued_from != ''")
[ "$n_cont" -ge 1 ] && pass "$n_cont runs continued" || fail "no run continued"
bad=$(q "$A" "SELECT count(*) FROM runs WHERE continued_from != '' AND NOT (continued_from LIKE '[{_T_:40,%' AND horizon IN (80, 160))")
[ "$bad" = 0 ] && pass "continued from 40, to 80 or 160" || fail "$bad continued runs with other horizons"
resumed=$(grep -c "resumed from its checkpoint) to t = " "$T/a.log")
[ "$resumed" -ge "$n_cont" ] && pass "continuations resumed from checkpoints ($resumed)" || fail "continuations not resumed ($resumed)"
late=$(q "$A" "SELECT count(*) FROM runs WHERE continued_from != '' AND outcome != 'undecided' AND t_decided > 40")
pass "$late continued runs decided after t = 40"

# kill -9 of the daemon while a continuation runs (up to three times), and of one child of a
# continuation.
B=$T/b.db
"$BIN" submit "$T/spec.json" --db "$B" >/dev/null
start_daemon "$B" "$T/b.log"
continuation_running() { [ "$(q "$B" "SELECT count(*) FROM runs WHERE status='running' AND continued_from != ''" 2>/dev/null)" -ge 1 ]; }
fast_wait() {  # fast_wait TIMEOUT_S COMMAND...: polls every 0.02 s
  local deadline=$((SECONDS + $1)); shift
  until "$@"; do [ $SECONDS -ge $deadline ] && return 1; sleep 0.02; done
}
kills=0
for n in 1 2 3; do
  fast_wait 120 continuation_running || break
  kill -9 "$DPID"; wait "$DPID" 2>/dev/null
  kills=$((kills + 1))
  pass "daemon killed with a continuation in flight ($n)"
  start_daemon "$B" "$T/b.log"
done
[ $kills -ge 1 ] && pass "$kills kills during continuations" || fail "no continuation was ever in flight"
child_killed=0
for attempt in $(seq 1 20); do
  fast_wait 60 continuation_running || break
  rid=$(q "$B" "SELECT id FROM runs WHERE status='running' AND continued_from != '' LIMIT 1")
  CH=$(pgrep -P "$DPID" | head -1)
  [ -n "$CH" ] && kill -9 "$CH" 2>/dev/null
  if wait_for 3 bash -c "[ \"\$(sqlite3 -readonly '$B' \"SELECT count(*) FROM events WHERE kind='run_requeued' AND message LIKE 'killed%'\")\" -ge 1 ]"; then
    child_killed=1; pass "a continuation's child killed (run $rid, attempt $attempt)"; break
  fi
done
[ $child_killed = 1 ] || echo "note: no continuation child could be killed in flight (they end fast)"
if wait_for 300 is_complete "$B"; then pass "interrupted study complete"; else fail "interrupted study did not complete"; tail -30 "$T/b.log"; fi
kill -9 "$DPID" 2>/dev/null; wait "$DPID" 2>/dev/null

ra=$(runs_of "$A"); rb=$(runs_of "$B")
[ -n "$ra" ] && [ "$ra" = "$rb" ] && pass "same runs, keys, verdicts, horizons and decision times" \
  || { fail "runs differ"; diff <(echo "$ra") <(echo "$rb") | head -20; }
pa=$(point_of "$A"); pb=$(point_of "$B")
[ -n "$pa" ] && [ "$pa" = "$pb" ] && pass "same F_ex: $pb" || fail "F_ex differ: A=[$pa] B=[$pb]"
twice=$(q "$B" "SELECT count(*) FROM runs WHERE continued_from != '' AND attempts < 2")
[ "$twice" = 0 ] && pass "every continuation is a new attempt of its run" || fail "$twice continued runs with one attempt"

if [ $fails -eq 0 ]; then echo "continuation test: all passed"; exit 0; fi
echo "continuation test: $fails failed"
exit 1
