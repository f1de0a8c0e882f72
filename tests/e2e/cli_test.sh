#!/usr/bin/env bash
# End-to-end tests of the command line: every subcommand's --help and -h, unknown options;
# submit --if-absent; bad input is refused with the field named and nothing written; a run writes its result with logs on stderr only; a resumed run ends
# identical to an uninterrupted one; `threshold` brackets and estimates F_ex at a tiny point.
set -euo pipefail
bin=$(readlink -f "$1")
src=$(cd "$(dirname "$0")/../.." && pwd)
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
pass=0
fail=0
check() {  # check NAME COMMAND...: counts a pass when COMMAND succeeds
  local name="$1"; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAILED: $name"; fail=$((fail + 1)); fi
}

# --help and -h: every subcommand that `wetsweep --help` lists prints its usage on stdout and
# exits 0; an unknown option is exit 2 with the option named and the usage on stderr.
"$bin" --help > help.txt
cmds=$(awk '/^commands:/ { on = 1; next } on && /^  [a-z]+ / { print $1 }' help.txt)
check "--help lists the subcommands" test "$(echo "$cmds" | wc -w)" -ge 9
for c in $cmds; do
  for h in --help -h; do
    set +e; "$bin" "$c" "$h" > out.txt 2> err.txt; rc=$?; set -e
    check "$c $h exit 0" test "$rc" = 0
    check "$c $h usage on stdout" grep -q "^usage: wetsweep $c" out.txt
    check "$c $h nothing on stderr" test ! -s err.txt
  done
  set +e; "$bin" "$c" --no-such-option > out.txt 2> err.txt; rc=$?; set -e
  check "$c unknown option exit 2" test "$rc" = 2
  check "$c unknown option named" grep -q -- "--no-such-option" err.txt
  check "$c unknown option: usage" grep -q "^usage: wetsweep $c" err.txt
  check "$c unknown option: stdout clean" test ! -s out.txt
  "$bin" help "$c" > out.txt
  check "help $c" grep -q "^usage: wetsweep $c" out.txt
done
set +e; "$bin" frobnicate > out.txt 2> err.txt; rc=$?; set -e
check "unknown subcommand exit 2" test "$rc" = 2
check "unknown subcommand named" grep -q "unknown subcommand 'frobnicate'" err.txt
# an option of another subcommand is unknown here too
set +e; "$bin" cancel 1 --json --db x.db 2> err.txt; rc=$?; set -e
check "cancel --json refused" test "$rc" = 2
check "cancel --json named" grep -q "unknown option --json" err.txt
check "refused cancel makes no store" test ! -e x.db

# submit --if-absent: the first submits, the second finds the study by its name and stores
# nothing; without the flag a second study of that name is stored
cat > spec.json <<'JSON'
{"name": "cli-once", "grid": {"L": 6, "h": 2, "E_cb": 0.375, "s_cb": 0.0625},
 "protocol": {"t_max": 20, "tolerance": 0.2, "batch": 2, "seed": 3, "max_runs": 2}}
JSON
"$bin" submit spec.json --db s.db --if-absent > first.txt 2> /dev/null
"$bin" submit spec.json --db s.db --if-absent > second.txt 2> second_err.txt
check "if-absent submits the first" python3 -c "
import json; a = json.load(open('first.txt')); assert a['submitted'] is True and a['id'] == 1, a"
check "if-absent finds the stored study" python3 -c "
import json; b = json.load(open('second.txt')); assert b['submitted'] is False and b['id'] == 1 and b['name'] == 'cli-once', b"
check "if-absent says which study" grep -q "already stored as study 1" second_err.txt
check "if-absent stored one study" test "$(sqlite3 s.db 'SELECT count(*) FROM studies')" = 1
"$bin" submit spec.json --db s.db > third.txt 2> /dev/null
check "without --if-absent a second study" test "$(sqlite3 s.db "SELECT count(*) FROM studies WHERE name = 'cli-once'")" = 2
sed 's/cli-once/cli-other/' spec.json > other_spec.json
"$bin" submit other_spec.json --db s.db --if-absent > fourth.txt 2> /dev/null
check "if-absent submits another name" python3 -c "
import json; d = json.load(open('fourth.txt')); assert d['submitted'] is True and d['id'] == 3, d"

# status --watch: a line per interval (not a terminal: one per line) until Ctrl-C, which ends
# it with exit 0; a canceled study's watch ends by itself after one line.
"$bin" status 1 --watch --interval 0.2 --db s.db > watch.txt 2>&1 &
wpid=$!
sleep 1
kill -INT "$wpid"
set +e; wait "$wpid"; rc=$?; set -e
check "watch ends on Ctrl-C with exit 0" test "$rc" = 0
check "watch printed lines meanwhile" test "$(grep -c '^study 1 cli-once (queued): 0/[0-9]* points, 0 runs' watch.txt)" -ge 3
check "watch says there is no estimate yet" grep -q "no estimate yet" watch.txt
"$bin" cancel 2 --db s.db > /dev/null

# priority: a queued study's priority changes, with one event; bad values and finished studies
# are refused with the reason, and nothing changes.
"$bin" priority 1 40 --db s.db > prio.txt
check "priority answers the change" python3 -c "
import json; d = json.load(open('prio.txt')); assert d == {'id': 1, 'status': 'queued', 'priority': 40, 'was': 1}, d"
check "priority stored" test "$(sqlite3 s.db 'SELECT priority FROM studies WHERE id = 1')" = 40
check "priority logged" test "$(sqlite3 s.db "SELECT message FROM events WHERE kind = 'priority' AND study_id = 1")" = "priority 1 -> 40"
for bad in 0 101 4.5 high; do
  set +e; "$bin" priority 1 "$bad" --db s.db 2> err.txt; rc=$?; set -e
  check "priority $bad refused" test "$rc" = 2
  check "priority $bad: the range named" grep -q "priority must be an integer in \[1, 100\]" err.txt
done
set +e; "$bin" priority 2 5 --db s.db 2> err.txt; rc=$?; set -e
check "priority of a canceled study refused" test "$rc" = 1
check "priority refusal says canceled" grep -q "study 2 is canceled" err.txt
check "refused priorities change nothing" test "$(sqlite3 s.db 'SELECT group_concat(priority) FROM studies ORDER BY id')" = "40,1,1"
# retry: a study whose point failed (set up in SQL, as a lost node would leave it) runs again;
# a canceled study is refused, and an unknown one.
sqlite3 s.db "UPDATE points SET status = 'failed', stop_reason = 'run_failed', message = 'run 9 failed' WHERE study_id = 3;
              UPDATE studies SET status = 'failed', finished_at = 1 WHERE id = 3"
"$bin" retry 3 --db s.db > retry.txt
check "retry answers what it did" python3 -c "
import json; d = json.load(open('retry.txt'))
assert d == {'id': 3, 'was': 'failed', 'status': 'running', 'runs_requeued': 0, 'points_reopened': 1}, d"
check "retry reopened the point" test "$(sqlite3 s.db "SELECT status || ',' || message FROM points WHERE study_id = 3")" = "running,"
check "retry logged" test "$(sqlite3 s.db "SELECT count(*) FROM events WHERE kind = 'retried' AND study_id = 3")" = 1
set +e; "$bin" retry 2 --db s.db 2> err.txt; rc=$?; set -e
check "retry of a canceled study refused" test "$rc" = 1
check "retry refusal says canceled" grep -q "study 2 is canceled" err.txt
set +e; "$bin" retry 99 --db s.db 2> err.txt; rc=$?; set -e
check "retry of an unknown study refused" test "$rc" = 1
check "retry names the unknown study" grep -q "no study 99" err.txt
check "refused retries log nothing" test "$(sqlite3 s.db "SELECT count(*) FROM events WHERE kind = 'retried'")" = 1
timeout 10 "$bin" status 2 --watch --db s.db > watch2.txt
check "watch of a finished study ends by itself" test "$(wc -l < watch2.txt)" = 1
set +e; "$bin" status --watch --interval 0 --db s.db 2> err.txt; rc=$?; set -e
check "watch with a bad interval refused" test "$rc" = 2
check "bad interval named" grep -q "interval must be a number of seconds" err.txt

# gc: a dry run on a store without finished runs frees nothing; a bad policy is refused
"$bin" gc --db s.db --dry-run > gc.txt
check "gc dry run says what it would free" grep -q "^would free 0.0 MB: 0 checkpoints" gc.txt
set +e; "$bin" gc --db s.db --keep-checkpoints some 2> err.txt; rc=$?; set -e
check "gc with a bad policy refused" test "$rc" = 2
check "gc names the policies" grep -q "undecided, all or none" err.txt

# bad scene: exit 2, every field named, no result file
echo '{"L": 3, "h": 5, "F": -1, "colour": 1}' > bad.json
set +e; "$bin" run bad.json --out r.json 2> err.txt; rc=$?; set -e
check "bad scene exit code" test "$rc" = 2
check "bad scene names colour" grep -q "'colour': unknown key" err.txt
check "bad scene names F" grep -q "'F': must be a finite number >= 0" err.txt
check "bad scene names L" grep -q "'L': box too small" err.txt
check "bad scene writes nothing" test ! -e r.json

# bad point: exit 2, fields named, nothing written
echo '{"L": 10, "h": 4, "F": 1, "tolerance": 0, "method": "magic"}' > badpt.json
set +e; "$bin" threshold badpt.json --out t.json 2> err.txt; rc=$?; set -e
check "bad point exit code" test "$rc" = 2
check "bad point names F" grep -q "'F': not allowed" err.txt
check "bad point names tolerance" grep -q "'tolerance': must be a number in (0, 1], got 0" err.txt
check "bad point names method" grep -q "'method'" err.txt
check "bad point writes nothing" test ! -e t.json

# a good run: result written, nothing on stdout
echo '{"L": 6, "h": 2, "F": 0.5, "t_max": 12, "seed": 4}' > scene.json
"$bin" run scene.json --out full.json > out.txt 2> log.txt
check "run writes result" python3 -c "import json; r = json.load(open('full.json')); assert r['t_end'] == 12 and r['scene']['N'] > 0"
check "run keeps stdout clean" test ! -s out.txt
check "run logs progress" grep -q "done: t = 12" log.txt

# resume: a run stopped half-way (t_max 6, checkpoint at the end) and resumed to 12 ends
# exactly as the uninterrupted one (everything but perf)
echo '{"L": 6, "h": 2, "F": 0.5, "t_max": 6, "seed": 4}' > half.json
"$bin" run half.json --out half_out.json --checkpoint ck.bin 2> /dev/null
check "checkpoint written" test -s ck.bin
"$bin" run scene.json --out resumed.json --resume ck.bin 2> /dev/null
check "resumed run equals the uninterrupted one" python3 -c "
import json
a, b = json.load(open('full.json')), json.load(open('resumed.json'))
for r in (a, b): r.pop('perf')
assert a == b, [k for k in a if a[k] != b[k]]"
echo '{"L": 6, "h": 2, "F": 0.5, "t_max": 12, "seed": 5}' > other.json
set +e; "$bin" run other.json --out other_out.json --resume ck.bin 2> err.txt; rc=$?; set -e
check "resume of another scene refused" test "$rc" = 2
check "resume mismatch explained" grep -q "belongs to another scene" err.txt
check "refused resume writes nothing" test ! -e other_out.json
printf 'WETSWCK\0garbage' > junk.bin
set +e; "$bin" run scene.json --out junk_out.json --resume junk.bin 2> err.txt; rc=$?; set -e
check "corrupt checkpoint refused" test "$rc" != 0
check "corrupt checkpoint explained" grep -qi "checkpoint" err.txt
check "corrupt checkpoint writes nothing" test ! -e junk_out.json

# judge: a judged run judged again gives the verdicts it was written with; a result without
# the criteria's columns is named on stderr (exit 1); no arguments is a usage error (exit 2)
echo '{"L": 6, "h": 2, "F": 0.3, "t_max": 80, "seed": 4}' > judged.json
"$bin" run judged.json --out judged_out.json --judge 2> /dev/null
"$bin" judge judged_out.json > judge.txt
check "judge gives the stored verdicts" python3 -c "
import json
r = json.load(open('judged_out.json')); j = json.loads(open('judge.txt').read())
assert j['stored']['primary'] == {'outcome': r['verdict']['outcome'], 't_decided': r['verdict']['t_decided']}, j
assert j['now']['primary'] == j['stored']['primary'] and j['now']['second'] == j['stored']['second'], j
assert j['changed'] == {'primary': False, 'second': False} and j['file'] == 'judged_out.json', j"
python3 -c "
import json
r = json.load(open('judged_out.json')); del r['series']['ruptures']; json.dump(r, open('cut.json', 'w'))"
set +e; "$bin" judge judged_out.json cut.json > judge2.txt 2> err.txt; rc=$?; set -e
check "judge of a cut series fails" test "$rc" = 1
check "judge names the file and the column" grep -q "cut.json: series has no column ruptures" err.txt
check "judge still judges the good file" test "$(wc -l < judge2.txt)" = 1
"$bin" judge judged_out.json --theta-safe 0 > judge4.txt
check "judge: the fold margin leaves an arrest as it was" python3 -c "
import json; j = json.loads(open('judge4.txt').read())
assert j['stored']['primary']['outcome'] == 'arrested' and j['now']['primary'] == j['stored']['primary'], j"
set +e; "$bin" judge judged_out.json --theta-safe -1 2> err.txt; rc=$?; set -e
check "judge with a negative margin refused" test "$rc" = 2
check "judge names the bad margin" grep -q "theta-safe must be a number >= 0, got '-1'" err.txt
set +e; "$bin" judge 2> err.txt; rc=$?; set -e
check "judge without runs refused" test "$rc" = 2
check "judge says what it needs" grep -q "give either result files or --db PATH" err.txt

# judge --db: a store's runs made before the series kept the criteria's columns are named, not guessed
"$bin" import "$src/tests/fuzz/archive_regressions/good.wsa" --db judged.db > /dev/null
# import --checkpoints-from: a directory without checkpoints adopts none; one that is not there is named
mkdir -p old.runs
"$bin" import "$src/tests/fuzz/archive_regressions/good.wsa" --db adopt.db --checkpoints-from old.runs > adopt.json
check "import reports the checkpoints adopted" python3 -c "
import json; j = json.load(open('adopt.json')); assert j['checkpoints_adopted'] == 0 and j['runs_added'] >= 1, j"
set +e; "$bin" import "$src/tests/fuzz/archive_regressions/good.wsa" --db adopt2.db --checkpoints-from nowhere 2> err.txt; rc=$?; set -e
check "import from a missing directory fails" test "$rc" = 1
check "import names the missing directory" grep -q "checkpoints-from nowhere: not a directory (the archive itself was imported)" err.txt
check "import from a missing directory kept the archive" test "$(sqlite3 adopt2.db 'SELECT count(*) FROM runs')" -ge 1
set +e; "$bin" judge --db judged.db > judge3.txt 2> err.txt; rc=$?; set -e
check "judge --db of an old store fails" test "$rc" = 1
check "judge --db names the run and the column" grep -q "^error: run [0-9]*: series has no column" err.txt

# threshold at a tiny point: a bracket, an interval around the estimate, every run listed
echo '{"L": 6, "h": 2, "t_max": 120, "seed": 2, "tolerance": 0.2, "budget": 60}' > point.json
"$bin" threshold point.json --out th.json --jobs 2 2> th_log.txt
check "threshold result" python3 -c "
import json
r = json.load(open('th.json'))
assert r['bracketed'], r
lo, hi = r['interval']
assert 0 < lo <= r['F_ex'] <= hi, r
outs = {x['outcome'] for x in r['runs']}
assert 'flowing' in outs and 'arrested' in outs, outs
assert abs(r['cpu_s'] - sum(x['cpu_s'] for x in r['runs'])) < 1e-6 * max(1, r['cpu_s'])
"
check "threshold progress lines" grep -q "run   1: F = " th_log.txt

echo "$pass passed, $fail failed"
test "$fail" = 0
