#!/usr/bin/env bash
# Speed against error of the F_ex measurement at the reference point (h = 5, E_cb = 3/8,
# s_cb = 1/16): estimates F_ex under a range of settings (system size, forcing accuracy
# knob, early stopping, tolerance, estimator, point seed), writes one CSV row per estimate
# and plots CPU seconds against the error of F_ex L relative to the most accurate setting
# of the same L (gnuplot).
#
#   studies/tradeoff/run.sh [OUT_DIR]          # default: studies/tradeoff/results
#   L_LIST="10 15 20 30" JOBS=2 studies/tradeoff/run.sh
#
# Each setting is one `wetsweep threshold` call; finished ones are kept (OUT_DIR/runs/*.json)
# and skipped when the script is run again, so it can be stopped and resumed.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
out="${1:-studies/tradeoff/results}"
L_LIST="${L_LIST:-10}"
JOBS="${JOBS:-2}"
T_MAX="${T_MAX:-600}"
mkdir -p "$out/runs"
bin="${WETSWEEP_BIN:-build/wetsweep}"
[ -x "$bin" ] || { echo "tradeoff: build first (bash scripts/test.sh or cmake --build build)" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "tradeoff: gnuplot is needed (apt-get install gnuplot-nox)" >&2; exit 1; }

# name method tolerance kick_dt early_stop seed
settings=(
  "best adaptive 0.01 0.025 true 1"
  "adaptive-tol2 adaptive 0.02 0.05 true 1"
  "adaptive-tol2-s2 adaptive 0.02 0.05 true 2"
  "adaptive-tol2-s3 adaptive 0.02 0.05 true 3"
  "adaptive-tol5 adaptive 0.05 0.05 true 1"
  "adaptive-tol5-s2 adaptive 0.05 0.05 true 2"
  "adaptive-tol2-noearly adaptive 0.02 0.05 false 1"
  "adaptive-tol2-kick0.1 adaptive 0.02 0.1 true 1"
  "adaptive-tol2-kick0.2 adaptive 0.02 0.2 true 1"
  "bisection-tol2 bisection 0.02 0.05 true 1"
  "bisection-tol2-s2 bisection 0.02 0.05 true 2"
  "bisection-tol5 bisection 0.05 0.05 true 1"
  "bisection-tol2-noearly bisection 0.02 0.05 false 1"
)

for L in $L_LIST; do
  for s in "${settings[@]}"; do
    read -r name method tol kick early seed <<<"$s"
    res="$out/runs/L${L}_${name}.json"
    [ -f "$res" ] && continue
    point="$out/runs/L${L}_${name}.point.json"
    printf '{"L": %s, "h": 5, "E_cb": 0.375, "s_cb": 0.0625, "t_max": %s, "kick_dt": %s, "seed": %s, "tolerance": %s, "budget": 3600, "method": "%s", "early_stop": %s}\n' \
      "$L" "$T_MAX" "$kick" "$seed" "$tol" "$method" "$early" > "$point"
    echo "tradeoff: L = $L, $name"
    "$bin" threshold "$point" --out "$res" --jobs "$JOBS" 2> "$out/runs/L${L}_${name}.log"
  done
done

python3 - "$out" <<'PY'
import json, glob, os, sys
out = sys.argv[1]
rows = []
for f in sorted(glob.glob(os.path.join(out, "runs", "L*_*.json"))):
    if f.endswith(".point.json"):
        continue
    r = json.load(open(f))
    L = r["point"]["L"]
    name = os.path.basename(f)[len("L%g_" % L):-len(".json")]
    rows.append(dict(L=L, setting=name, method=r["method"], tolerance=r["tolerance"],
                     kick_dt=r["point"]["kick_dt"], early_stop=r["early_stop"], seed=r["point"]["seed"],
                     F_ex=r["F_ex"], lo=r["interval"][0], hi=r["interval"][1], w=r["w"],
                     runs=len(r["runs"]), undecided=r["undecided"], cpu_s=r["cpu_s"], wall_s=r["wall_s"],
                     stop_reason=r["stop_reason"]))
best = {row["L"]: row["F_ex"] for row in rows if row["setting"] == "best"}
with open(os.path.join(out, "tradeoff.csv"), "w") as f:
    cols = ["L", "setting", "method", "tolerance", "kick_dt", "early_stop", "seed", "F_ex", "lo", "hi", "w",
            "F_ex_L", "rel_error_vs_best", "rel_half_width", "runs", "undecided", "cpu_s", "wall_s", "stop_reason"]
    f.write(",".join(cols) + "\n")
    for row in rows:
        row["F_ex_L"] = row["F_ex"] * row["L"]
        b = best.get(row["L"])
        row["rel_error_vs_best"] = abs(row["F_ex"] / b - 1) if b else float("nan")
        row["rel_half_width"] = (row["hi"] - row["lo"]) / 2 / row["F_ex"] if row["F_ex"] > 0 else float("nan")
        f.write(",".join(str(row[c]) for c in cols) + "\n")
print("tradeoff: wrote", os.path.join(out, "tradeoff.csv"), "with", len(rows), "rows")
PY

gnuplot <<GP
set terminal pngcairo size 900,600 noenhanced
set output "$out/tradeoff.png"
set datafile separator ","
set logscale xy
set xlabel "CPU seconds for the estimate"
set ylabel "|F_ex L / F_ex L (best setting) - 1|"
set title "F_ex at h = 5, E_cb = 3/8, s_cb = 1/16: cost against error"
set key outside right
set grid
plot "< awk -F, 'NR>1 && \$2!=\"best\" && \$3==\"adaptive\"' $out/tradeoff.csv" using 17:(\$13 > 1e-4 ? \$13 : 1e-4) with points pt 7 ps 1.5 title "adaptive", \
     "< awk -F, 'NR>1 && \$3==\"bisection\"' $out/tradeoff.csv" using 17:(\$13 > 1e-4 ? \$13 : 1e-4) with points pt 5 ps 1.5 title "bisection", \
     "< awk -F, 'NR>1' $out/tradeoff.csv" using 17:(\$13 > 1e-4 ? \$13 : 1e-4):2 with labels offset 0,1 font ",7" notitle
GP
echo "tradeoff: wrote $out/tradeoff.png"
