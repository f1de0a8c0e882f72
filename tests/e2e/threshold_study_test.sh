#!/usr/bin/env bash
# One estimator driver: `wetsweep threshold` on a point file and a one-point study with the
# same point and seed under `wetsweep serve` make the same runs in the same rounds (F, seed,
# outcome) and end with the same F_ex, to the last bit.
# usage: threshold_study_test.sh WETSWEEP_BINARY
set -uo pipefail
BIN=$(readlink -f "$1")
T=$(mktemp -d /tmp/wetsweep-threshold-study.XXXXXX)
DPID=
cleanup() {
  [ -n "$DPID" ] && kill -9 "$DPID" 2>/dev/null
  rm -rf "$T"
}
trap cleanup EXIT
source "$(dirname "${BASH_SOURCE[0]}")/lib.sh"

# A tiny point (176 particles, runs of at most t = 60) with every setting given once, in the
# point file's form and in the spec's.
cat >"$T/point.json" <<'J'
{"L": 6, "h": 2, "E_cb": 0.375, "s_cb": 0.0625, "t_max": 60, "seed": 11, "tolerance": 0.1,
 "cpu_budget_s": 0, "max_runs": 8, "batch": 2, "F_guess_L": 10, "cost_aware": true}
J
cat >"$T/spec.json" <<'J'
{"name": "one-point", "points": [{"L": 6, "h": 2, "E_cb": 0.375, "s_cb": 0.0625}],
 "protocol": {"t_max": 60, "seed": 11, "tolerance": 0.1, "cpu_budget_s": 0, "max_runs": 8, "batch": 2,
              "F_guess_L": 10, "cost_aware": true}}
J

"$BIN" threshold "$T/point.json" --out "$T/th.json" --jobs 2 2>"$T/th.log" || { fail "threshold"; tail "$T/th.log"; }
"$BIN" submit "$T/spec.json" --db "$T/s.db" >/dev/null || fail "submit"
"$BIN" serve --db "$T/s.db" --workers 1 --port 0 --web "$T" >"$T/serve.log" 2>&1 &
DPID=$!
point_finished() {
  python3 - "$T/s.db" <<'PY'
import sqlite3, sys
db = sqlite3.connect("file:%s?mode=ro" % sys.argv[1], uri=True)
row = db.execute("SELECT status FROM points").fetchone()
sys.exit(0 if row and row[0] in ("complete", "failed") else 1)
PY
}
wait_for 240 point_finished || { fail "study point did not finish"; tail "$T/serve.log"; }
kill -9 "$DPID" 2>/dev/null; wait "$DPID" 2>/dev/null; DPID=

check "same runs in the same rounds and the same F_ex" python3 - "$T/th.json" "$T/s.db" <<'PY'
import json, sqlite3, sys
th = json.load(open(sys.argv[1]))
db = sqlite3.connect("file:%s?mode=ro" % sys.argv[2], uri=True)
study = [(r, F, int(s), o) for r, F, s, o in db.execute(
    "SELECT pr.round, r.F, r.seed, r.outcome FROM point_runs pr JOIN runs r ON r.id = pr.run_id "
    "ORDER BY pr.round, r.id")]
mine = [(x["round"], x["F"], x["seed"], x["outcome"]) for x in th["runs"]]
status, F_ex = db.execute("SELECT status, F_ex FROM points").fetchone()
print("threshold:", mine, th["F_ex"])
print("study:    ", study, F_ex)
assert len(mine) >= 4, "too few runs to compare"
assert mine == study, "the runs differ"
assert status == th["status"] == "complete"
assert F_ex == th["F_ex"], (F_ex, th["F_ex"])
PY

# F_ex against observation time in the result, at t_max, 2 t_max and 4 t_max (the default
# t_max_long), every done run counted once at each horizon.
check "observation_time at 60, 120, 240 counting every run" python3 - "$T/th.json" <<'PY'
import json, sys
th = json.load(open(sys.argv[1]))
hz = th["observation_time"]["horizons"]
print([(h["T"], h["flowing"], h["arrested"], h["undecided"], h["censored"]) for h in hz])
assert [h["T"] for h in hz] == [60, 120, 240], [h["T"] for h in hz]
done = sum(1 for r in th["runs"] if r["outcome"] in ("flowing", "arrested", "undecided"))
for h in hz:
    assert h["flowing"] + h["arrested"] + h["undecided"] + h["censored"] == done, h
assert hz[0]["flowing"] + hz[0]["arrested"] == sum(1 for r in th["runs"] if r["outcome"] in ("flowing", "arrested"))
PY
# protocol.early_stop = false reaches the runs: judged, but every one runs to t_max (60), its
# verdict given at the end (the daemon's jobs once dropped the setting and stopped at the call).
python3 - "$T/point.json" "$T/late.json" <<'PY'
import json, sys
p = json.load(open(sys.argv[1]))
p.update({"early_stop": False, "max_runs": 4})
json.dump(p, open(sys.argv[2], "w"))
PY
"$BIN" threshold "$T/late.json" --out "$T/late_th.json" --jobs 2 2>"$T/late.log" || { fail "threshold without early stop"; tail "$T/late.log"; }
check "without early stop every run ends at t_max" python3 - "$T/late_th.json" <<'PY'
import json, sys
th = json.load(open(sys.argv[1]))
runs = [(r["F"], r["outcome"], r["t_decided"], r["t_end"]) for r in th["runs"]]
print(runs)
assert th["early_stop"] is False and len(runs) == 4
assert all(r["t_end"] == 60 for r in th["runs"]), runs
assert any(r["outcome"] != "undecided" and r["t_decided"] < 60 for r in th["runs"]), "no run was called before t_max"
PY

echo "$fails failed"
[ "$fails" = 0 ]
