#!/usr/bin/env bash
# End-to-end tests of the command line: bad input is refused with the field named and
# nothing written; a run writes its result with logs on stderr only; a resumed run ends
# identical to an uninterrupted one; `threshold` brackets and estimates F_ex at a tiny point.
set -euo pipefail
bin=$(readlink -f "$1")
dir=$(mktemp -d)
trap 'rm -rf "$dir"' EXIT
cd "$dir"
pass=0
fail=0
check() {  # check NAME COMMAND...: counts a pass when COMMAND succeeds
  local name="$1"; shift
  if "$@"; then pass=$((pass + 1)); else echo "FAILED: $name"; fail=$((fail + 1)); fi
}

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
