#!/usr/bin/env bash
# A short demo run of the engine: builds wetsweep if needed, runs a small scene
# (L = 10, h = 4, F = 0.3, t_max = 60; about 1,000 particles) and summarises the result.
# Files go to $DEMO_DIR if set, else to a new temporary directory; the path is printed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

command -v python3 >/dev/null 2>&1 || { echo "demo: python3 is needed for the summary" >&2; exit 1; }

if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build build -j 2 --target wetsweep

dir="${DEMO_DIR:-$(mktemp -d "${TMPDIR:-/tmp}/wetsweep-demo.XXXXXX")}"
mkdir -p "$dir"
scene="$dir/scene.json"
result="$dir/result.json"
echo '{"L": 10, "h": 4, "F": 0.3, "t_max": 60}' > "$scene"

echo "demo: running build/wetsweep run $scene --out $result"
build/wetsweep run "$scene" --out "$result"

python3 - "$result" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
n = r["scene"]["N"]
ser = r["series"]
led = r["ledger"]
print("N                     %d" % n)
print("t_end                 %g" % r["t_end"])
print("final E_y/N           %.4g" % (ser["E_y"][-1] / n))
print("bridges               %d (mean coordination %.2f)" % (r["counters"]["bridges"], 2.0 * r["counters"]["bridges"] / n))
ts = ser["t"]
picks = [k for k in range(len(ts)) if ts[k] > 0 and abs(ts[k] / (ts[-1] / 4) - round(ts[k] / (ts[-1] / 4))) < 1e-9]
print("E_y/N over time       " + "  ".join("t=%g: %.3g" % (ts[k], ser["E_y"][k] / n) for k in picks))
print("ruptures              %d" % r["counters"]["ruptures"])
print("ledger relative drift %.2e" % led["relative_drift"])
print("events/s              %.3g (%d physical events in %.2f s)" % (
    r["perf"]["events_per_s"], r["perf"]["events"], r["perf"]["wall_s"]))
print("result                %s" % sys.argv[1])
PY
