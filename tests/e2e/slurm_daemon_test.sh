#!/usr/bin/env bash
# End-to-end test of the daemon's Slurm executor against a real single-node cluster
# (scripts/slurm_up.sh, in its own directory and on its own ports; stopped by
# scripts/slurm_down.sh whatever happens):
#   1. studies/smoke.json through a local-executor daemon (database B): the reference F_ex.
#   2. The same spec through `wetsweep serve --executor slurm` (database A); the daemon is
#      killed with SIGKILL once, after >= 2 runs are done and while jobs of it are in the queue,
#      and started again. The new daemon must adopt the jobs it finds in the queue by the
#      records in their run directories (no new run_started event, the same Slurm job id), the
#      study must complete, Slurm must have run exactly one job per run_started event (nothing
#      resubmitted), no finished run may run again, and the F_ex values must equal B's to the
#      last digit.
#   3. Cancel through Slurm: a second study (smoke with another seed) is canceled with
#      `wetsweep cancel 2`; no job of ours may be left in the queue a few seconds later.
# Prints ok/FAIL lines and measured timings; exits non-zero on any failure. Needs root,
# slurm-wlm and munge (scripts/setup.sh).
# usage: slurm_daemon_test.sh WETSWEEP_BINARY SOURCE_DIR
# Environment: WETSWEEP_SLURM_DAEMON_TEST_DIR (cluster directory, default
# /tmp/wetsweep-slurm-daemon-test), WETSWEEP_SLURM_DAEMON_TEST_PORT (default 6837; slurmd takes
# the next port), WETSWEEP_KEEP=1 keeps the work directory even when everything passed.
set -uo pipefail
BIN=$(readlink -f "${1:?usage: slurm_daemon_test.sh WETSWEEP_BINARY SOURCE_DIR}")
SRC=$(cd "${2:?usage: slurm_daemon_test.sh WETSWEEP_BINARY SOURCE_DIR}" && pwd)
export WETSWEEP_SLURM_DIR=${WETSWEEP_SLURM_DAEMON_TEST_DIR:-/tmp/wetsweep-slurm-daemon-test}
export WETSWEEP_SLURM_PORT=${WETSWEEP_SLURM_DAEMON_TEST_PORT:-6837}
T=$(mktemp -d /tmp/wetsweep-slurm-daemon-work.XXXXXX)
PIDS=()
cleanup() {
  for p in "${PIDS[@]}"; do kill -9 "$p" 2>/dev/null; done
  [ -n "${NODE:-}" ] && timeout 10 scontrol update nodename="$NODE" state=resume >/dev/null 2>&1
  bash "$SRC/scripts/slurm_down.sh" "$WETSWEEP_SLURM_DIR" || true
  if [ "$fails" -eq 0 ] && [ "${WETSWEEP_KEEP:-0}" != 1 ]; then rm -rf "$T"; else echo "work directory kept: $T"; fi
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"
now() { date +%s.%N; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
q() { sqlite3 -readonly "$1" "$2"; }

SPEC=$SRC/studies/smoke.json
[ -x "$BIN" ] || { echo "slurm_daemon_test: $BIN is not an executable" >&2; fails=1; exit 1; }

# ---- the cluster ----
t_up=$(now)
if ! env_lines=$(bash "$SRC/scripts/slurm_up.sh" "$WETSWEEP_SLURM_DIR"); then
  fail "private Slurm did not start in $WETSWEEP_SLURM_DIR (port $WETSWEEP_SLURM_PORT)"
  exit 1
fi
eval "$env_lines"
pass "private Slurm up in $(since "$t_up") s ($SLURM_CONF)"
JOBCOMP=$WETSWEEP_SLURM_DIR/log/jobcomp.txt

study_status() { q "$1" "SELECT status FROM studies WHERE id=${2:-1}" 2>/dev/null; }
is_complete() { [ "$(study_status "$1")" = complete ]; }
runs_done() { q "$1" "SELECT count(*) FROM runs WHERE status='done'" 2>/dev/null || echo 0; }

# ---- 1. the reference: a local-executor daemon on B ----
B=$T/b.db
"$BIN" submit "$SPEC" --db "$B" >/dev/null || fail "submit to B"
t0=$(now)
"$BIN" serve --db "$B" --workers 2 --port 0 --checkpoint-every 0.2 --web "$T" >"$T/b.log" 2>&1 &
PIDS+=($!)
BPID=$!
if wait_for 300 is_complete "$B"; then
  local_s=$(since "$t0")
  pass "local reference complete in $local_s s ($(runs_done "$B") runs)"
else
  local_s=NA
  fail "local reference did not complete"
  tail -20 "$T/b.log"
fi
kill -9 "$BPID" 2>/dev/null
wait "$BPID" 2>/dev/null

# ---- 2. the same spec through Slurm on A, with a kill -9 of the daemon ----
A=$T/a.db
RUNS=$A.runs
"$BIN" submit "$SPEC" --db "$A" >/dev/null || fail "submit to A"
start_slurm_daemon() {  # log -> DPID
  "$BIN" serve --executor slurm --workers 2 --max-jobs 2 --poll-interval 0.5 --checkpoint-every 0.2 \
    --port 0 --db "$A" --web "$T" >"$1" 2>&1 &
  DPID=$!
  PIDS+=("$DPID")
}
# The job-name prefix of A: "ws-" + 8 hex digits + "-", the start of every name in a slurm_job record.
PREFIX=
find_prefix() {
  local f
  for f in "$RUNS"/r*/slurm_job; do
    [ -f "$f" ] || continue
    PREFIX=$(cut -c1-12 "$f")
    [[ "$PREFIX" =~ ^ws-[0-9a-f]{8}-$ ]] && return 0
  done
  PREFIX=
  return 1
}
# Our jobs still pending or running ("ID|NAME|STATE" lines).
our_active() { timeout 10 squeue -h -r --me -o '%i|%j|%T' 2>/dev/null | awk -F'|' -v p="$PREFIX" 'index($2, p) == 1'; }
record_id() { awk '{ print $3 }' "$RUNS/r$1/slurm_job" 2>/dev/null; }
NODE=$(timeout 10 sinfo -h -N -o '%N' | head -n 1)
drain() { timeout 10 scontrol update nodename="$NODE" state=drain reason=wetsweep-slurm-daemon-test; }
resume() { timeout 10 scontrol update nodename="$NODE" state=resume; }
# The moment to kill: >= 2 runs done, and a run in flight whose job (by the id in its slurm_job
# record) is PENDING: the node is drained by then, so the job stays queued while no daemon
# watches and is still queued when the next daemon looks.
kill_moment() {
  [ -n "$PREFIX" ] || find_prefix || return 1
  local active r id
  active=$(our_active)
  for r in $(q "$A" "SELECT id FROM runs WHERE status='running'" 2>/dev/null); do
    id=$(record_id "$r")
    [ -n "$id" ] && echo "$active" | grep -q "^$id|[^|]*|PENDING$" && return 0
  done
  return 1
}
two_done() { [ "$(runs_done "$A")" -ge 2 ]; }

t1=$(now)
start_slurm_daemon "$T/a1.log"
QUEUED=()   # runs in flight whose job was PENDING at the kill
IN_FLIGHT=()
BYNAME=
declare -A ID_AT_KILL
events_at_kill=0
wait_for 240 two_done || fail "fewer than 2 runs done through Slurm after 240 s"
drain || fail "scontrol could not drain node $NODE"
t_drain=$(now)
if wait_for 120 kill_moment; then
  kill -9 "$DPID"
  wait "$DPID" 2>/dev/null
  up1=$(since "$t1")
  # What the next daemon must find: the store's runs in flight and the queue, right now.
  snap=$(q "$A" "SELECT 'run', id FROM runs WHERE status='running'; SELECT 'events', max(id) FROM events; SELECT 'done', count(*) FROM runs WHERE status='done'")
  active_at_kill=$(our_active)
  events_at_kill=$(echo "$snap" | awk -F'|' '$1 == "events" { print $2 }')
  done_at_kill=$(echo "$snap" | awk -F'|' '$1 == "done" { print $2 }')
  for r in $(echo "$snap" | awk -F'|' '$1 == "run" { print $2 }'); do
    IN_FLIGHT+=("$r")
    id=$(record_id "$r")
    # Only a PENDING job is sure to be still queued when the next daemon looks (the node is
    # drained); one already RUNNING may finish while no daemon watches.
    if [ -n "$id" ] && echo "$active_at_kill" | grep -q "^$id|[^|]*|PENDING$"; then
      QUEUED+=("$r")
      ID_AT_KILL[$r]=$id
    fi
  done
  # As if that daemon had died between sbatch and recording the job's id: the next one must
  # find the job by its name (and array task) alone.
  BYNAME=${QUEUED[0]:-}
  if [ -n "$BYNAME" ]; then
    awk '{ print $1, $2 }' "$RUNS/r$BYNAME/slurm_job" >"$RUNS/r$BYNAME/slurm_job.tmp" &&
      mv "$RUNS/r$BYNAME/slurm_job.tmp" "$RUNS/r$BYNAME/slurm_job"
  fi
  pass "daemon killed after $up1 s with $done_at_kill runs done, node drained; in the queue: $(echo "$active_at_kill" | awk -F'|' '{ printf "%s%s %s", (NR > 1 ? ", " : ""), $1, $3 }') (runs ${QUEUED[*]}; run $BYNAME's record keeps only the job name)"
else
  fail "never saw a job of the daemon pending on the drained node"
  tail -30 "$T/a1.log"
  kill -9 "$DPID" 2>/dev/null
  up1=$(since "$t1")
fi
t2=$(now)
start_slurm_daemon "$T/a2.log"
A2PID=$DPID
serving() { grep -q "serving" "$T/a2.log"; }
wait_for 60 serving || fail "the second daemon did not start: $(tail -5 "$T/a2.log")"
resume || fail "scontrol could not resume node $NODE"
drained_s=$(since "$t_drain")
if wait_for 400 is_complete "$A"; then
  slurm_s=$(awk -v a="$up1" -v b="$(since "$t2")" 'BEGIN { printf "%.1f", a + b }')
  pass "study complete through Slurm in $slurm_s s of daemon time ($drained_s s of it with the node drained; local: $local_s s)"
else
  slurm_s=NA
  fail "study did not complete through Slurm"
  tail -30 "$T/a2.log"
fi
[ -n "$PREFIX" ] || find_prefix

# Adopted, not resubmitted: no run_started event since the kill but one per continuation (an
# adopted run that ends undecided is resumed to a longer horizon as a new job, legitimately),
# the same job id while it was not continued, done.
if [ "${#QUEUED[@]}" -ge 1 ]; then
  bad=
  for r in "${QUEUED[@]}"; do
    grep -q "run $r still running in the executor: adopted" "$T/a2.log" || bad+=" r$r:not-adopted"
    grep -q "slurm: adopted run $r (job ${ID_AT_KILL[$r]}, PENDING)" "$T/a2.log" || bad+=" r$r:not-adopted-as-pending-job-${ID_AT_KILL[$r]}"
    n=$(q "$A" "SELECT count(*) FROM events WHERE kind='run_started' AND run_id=$r AND id > $events_at_kill")
    nc=$(q "$A" "SELECT count(*) FROM events WHERE kind='run_continued' AND run_id=$r AND id > $events_at_kill")
    [ "$n" = "$nc" ] || bad+=" r$r:$n-new-run_started-for-$nc-continuations"
    # Its first run_done after the kill is the adopted job's: it comes before any new start.
    first_done=$(q "$A" "SELECT IFNULL(min(id), 0) FROM events WHERE kind='run_done' AND run_id=$r AND id > $events_at_kill")
    first_start=$(q "$A" "SELECT IFNULL(min(id), 0) FROM events WHERE kind='run_started' AND run_id=$r AND id > $events_at_kill")
    [ "$first_done" -gt 0 ] && { [ "$first_start" = 0 ] || [ "$first_done" -lt "$first_start" ]; } || bad+=" r$r:started-again-before-its-job-ended"
    [ "$nc" -gt 0 ] || [ "$(record_id "$r")" = "${ID_AT_KILL[$r]}" ] || bad+=" r$r:job-${ID_AT_KILL[$r]}->$(record_id "$r")"
    [ "$(q "$A" "SELECT status FROM runs WHERE id=$r")" = done ] || bad+=" r$r:not-done"
  done
  [ -z "$bad" ] && pass "queued jobs adopted, not resubmitted: $(grep 'slurm: adopted' "$T/a2.log" | sed 's/.*slurm: //' | paste -sd';' -)" \
    || fail "adoption:$bad"
  [ -n "$BYNAME" ] && [ -z "$(echo "$bad" | grep -o " r$BYNAME:[a-z-]*")" ] \
    && pass "run $BYNAME found again by its job name alone (job ${ID_AT_KILL[$BYNAME]}, id written back to its record)"
  nad=$(grep -c 'not adopted' "$T/a2.log")
  [ "$nad" -gt 0 ] && echo "note: $nad run(s) in flight had no job in the queue and were started again"
else
  fail "no job was in the queue at the kill: adoption not tested"
fi

# Exactly one Slurm job per run_started event: nothing was submitted twice.
started=$(q "$A" "SELECT count(*) FROM events WHERE kind='run_started'")
slurm_jobs() { awk -v p="Name=$PREFIX" 'index($0, p) { n++ } END { print n + 0 }' "$JOBCOMP" 2>/dev/null || echo 0; }
jobs_match() { [ "$(slurm_jobs)" -ge "$started" ]; }
wait_for 20 jobs_match
njobs=$(slurm_jobs)
[ -n "$PREFIX" ] && [ "$njobs" = "$started" ] && pass "one Slurm job per run_started event ($njobs)" \
  || fail "Slurm ran $njobs jobs named $PREFIX* for $started run_started events"
# No run started more often than its requeues, cancels and continuations (an undecided run
# resumed to a longer horizon) call for; no finished run again except by a continuation.
extra=$(q "$A" "SELECT count(*) FROM runs r WHERE (SELECT count(*) FROM events e WHERE e.run_id=r.id AND e.kind='run_started') > 1 + (SELECT count(*) FROM events e WHERE e.run_id=r.id AND e.kind IN ('run_requeued','run_canceled','run_continued'))")
[ "$extra" = 0 ] && pass "no run started more often than necessary ($started starts, $(q "$A" "SELECT count(*) FROM events WHERE kind='run_requeued'") requeued)" \
  || fail "$extra run(s) started more often than necessary"
# A start after a run's last run_done before it is a restart unless a run_continued lies between.
again=$(q "$A" "SELECT count(*) FROM events s JOIN events d ON d.run_id=s.run_id AND d.kind='run_done' AND s.kind='run_started' AND s.id > d.id
  WHERE NOT EXISTS (SELECT 1 FROM events c WHERE c.run_id=s.run_id AND c.kind='run_continued' AND c.id > d.id AND c.id < s.id)")
twice=$(q "$A" "SELECT count(*) FROM (SELECT run_id AS rid, count(*) AS n FROM events WHERE kind='run_done' GROUP BY run_id)
  WHERE n > 1 + (SELECT count(*) FROM events c WHERE c.run_id=rid AND c.kind='run_continued')")
[ "$again" = 0 ] && [ "$twice" = 0 ] && pass "no finished run ran twice" || fail "finished runs restarted: $again, recorded twice: $twice"
nohost=$(q "$A" "SELECT count(*) FROM runs WHERE status='done' AND IFNULL(host,'')=''")
[ "$nohost" = 0 ] && pass "every done run records its node ($(q "$A" "SELECT group_concat(DISTINCT host) FROM runs WHERE status='done'"))" \
  || fail "$nohost done run(s) without a host"
[ -z "$(our_active)" ] && pass "no job of the study left in the queue" || fail "jobs left in the queue: $(our_active | tr '\n' ' ')"

# Same F_ex at every point, to the last digit.
ra=$(q "$A" "SELECT idx, quote(F_ex), quote(lo), quote(hi), runs, status FROM points ORDER BY idx")
rb=$(q "$B" "SELECT idx, quote(F_ex), quote(lo), quote(hi), runs, status FROM points ORDER BY idx")
if [ -n "$ra" ] && [ "$ra" = "$rb" ]; then pass "same F_ex as the local executor: $(echo $ra)"; else fail "F_ex differ: slurm=[$(echo $ra)] local=[$(echo $rb)]"; fi

# Latencies, over the runs not in flight at the kill (final attempts): run_started -> the job
# runs on its node (job.sh writes DIR/host first), the job's exit_code -> run_done stored, and
# the overhead of a run: run_started -> run_done minus the engine's own wall time (both executors).
lat=$T/latency.txt
: >"$lat"
skip=" ${IN_FLIGHT[*]} "
for r in $(q "$A" "SELECT id FROM runs WHERE status='done'"); do
  [[ "$skip" == *" $r "* ]] && continue
  d=$RUNS/r$r
  [ -f "$d/host" ] && [ -f "$d/exit_code" ] || continue
  s=$(q "$A" "SELECT max(at) FROM events WHERE kind='run_started' AND run_id=$r")
  e=$(q "$A" "SELECT max(at) FROM events WHERE kind='run_done' AND run_id=$r")
  echo "$s $(stat -c %.9Y "$d/host") $(stat -c %.9Y "$d/exit_code") $e" >>"$lat"
done
stats() {  # FILE COLUMN-EXPRESSION -> "median M s, max X s"
  awk "{ print $2 }" "$1" | sort -g | awk '{ v[NR] = $1 } END { if (NR) printf "median %.2f s, max %.2f s (%d runs)", v[int((NR + 1) / 2)], v[NR], NR }'
}
overhead() {  # DB -> FILE of run_done - run_started - wall_s
  q "$1" "SELECT (SELECT max(at) FROM events e WHERE e.run_id=r.id AND e.kind='run_done') - (SELECT max(at) FROM events e WHERE e.run_id=r.id AND e.kind='run_started') - r.wall_s FROM runs r WHERE r.status='done' AND r.id NOT IN (0${IN_FLIGHT[*]/#/,})" >"$2"
}
if [ -s "$lat" ]; then
  echo "timing: Slurm start latency (run_started -> running on the node): $(stats "$lat" '$2 - $1')"
  echo "timing: Slurm end latency (exit_code written -> run_done stored): $(stats "$lat" '$4 - $3')"
fi
overhead "$A" "$T/overhead_a.txt"
overhead "$B" "$T/overhead_b.txt"
echo "timing: overhead per run (run_started -> run_done minus the engine's wall time): Slurm $(stats "$T/overhead_a.txt" '$1'); local $(stats "$T/overhead_b.txt" '$1')"
echo "timing: smoke study: local $local_s s, Slurm $slurm_s s (daemon time, one kill, node drained $drained_s s)"

# ---- 3. cancel through Slurm ----
# The node is drained again, so that the second study's jobs are sure to be queued when it is
# canceled (smoke's runs take about a second).
sed -e 's/"seed": 7/"seed": 8/' -e 's/"name": "smoke"/"name": "smoke-cancel"/' "$SPEC" >"$T/smoke2.json"
drain || fail "scontrol could not drain node $NODE"
"$BIN" submit "$T/smoke2.json" --db "$A" >/dev/null || fail "submit of the second study"
have_active() { [ -n "$(our_active)" ]; }
if kill -0 "$A2PID" 2>/dev/null && wait_for 60 have_active; then
  sleep 1
  before=$(our_active | wc -l)
  tc=$(now)
  out=$("$BIN" cancel 2 --db "$A")
  echo "$out" | grep -q '"canceled"' && pass "cancel: $out" || fail "cancel said: $out"
  no_active() { [ -z "$(our_active)" ]; }
  if wait_for 10 no_active; then
    pass "no job of the canceled study left in the queue after $(since "$tc") s ($before were)"
  else
    fail "jobs of the canceled study still queued: $(our_active | tr '\n' ' ')"
  fi
  no_running() { [ "$(q "$A" "SELECT count(*) FROM runs r JOIN point_runs pr ON pr.run_id=r.id JOIN points p ON p.id=pr.point_id WHERE p.study_id=2 AND r.status='running'")" = 0 ]; }
  nc=$(grep -c 'slurm: canceled run' "$T/a2.log")
  wait_for 10 no_running && [ "$nc" -ge 1 ] && pass "canceled study's runs stopped ($(q "$A" "SELECT count(*) FROM events WHERE kind='run_canceled'") run_canceled events, $nc scancel calls)" \
    || fail "canceled study: $nc scancel calls, running runs left: $(q "$A" "SELECT count(*) FROM runs WHERE status='running'")"
  [ "$(study_status "$A" 2)" = canceled ] && [ "$(study_status "$A" 1)" = complete ] && pass "study 2 canceled, study 1 untouched" \
    || fail "studies: 1 $(study_status "$A" 1), 2 $(study_status "$A" 2)"
else
  fail "no job of the second study appeared in the queue"
  tail -20 "$T/a2.log"
fi
resume
kill -TERM "$A2PID" 2>/dev/null
wait "$A2PID" 2>/dev/null

if [ $fails -eq 0 ]; then echo "slurm daemon test: all passed"; exit 0; fi
for f in "$WETSWEEP_SLURM_DIR/log/slurmctld.log" "$WETSWEEP_SLURM_DIR/log/slurmd.log"; do
  echo "---- last lines of $f ----"
  tail -n 20 "$f" 2>/dev/null
done
echo "slurm daemon test: $fails failed"
exit 1
