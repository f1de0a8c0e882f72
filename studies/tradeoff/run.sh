#!/usr/bin/env bash
# Speed against error of the F_ex measurement at the reference point (h = 5, E_cb = 3/8,
# s_cb = 1/16): estimates F_ex under a range of settings (system size, forcing accuracy
# knob, early stopping, tolerance, estimator, point seed), writes one CSV row per estimate
# and plots CPU seconds against the error of F_ex L relative to the most accurate setting
# of the same L (gnuplot).
#
#   studies/tradeoff/run.sh [OUT_DIR]          # default: studies/tradeoff/results
#   L_LIST="10 15 20 30" JOBS=2 studies/tradeoff/run.sh
#   L_LIST=20 SETTINGS="adaptive-tol2-cost bisection-tol2-noearly" studies/tradeoff/run.sh
#
# Each setting is one `wetsweep threshold` call; finished ones are kept (OUT_DIR/runs/*.json)
# and skipped when the script is run again, so it can be stopped and resumed. SETTINGS picks
# settings by name (default: all). F_guess is 12 / L (F_ex L is about 12.5 at L = 10), so the
# bracket costs the same few runs at every L. `threshold` runs each point through the daemon's
# own rounds (batch 2) and mixes the seed as a study does; the results committed before that
# change were made with its older driver (a proposal whenever a job freed, the seed unmixed),
# so a rerun of a setting gives other runs than its stored file.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/../.."
out="${1:-studies/tradeoff/results}"
L_LIST="${L_LIST:-10}"
JOBS="${JOBS:-2}"
T_MAX="${T_MAX:-400}"
SETTINGS="${SETTINGS:-}"
# COST_AWARE=true runs every adaptive setting with the cost-aware proposals, the service's own
# policy (the settings' last column otherwise; bisection ignores it).
COST_AWARE="${COST_AWARE:-}"
mkdir -p "$out/runs"
bin="${WETSWEEP_BIN:-build/wetsweep}"
[ -x "$bin" ] || { echo "tradeoff: build first (bash scripts/test.sh or cmake --build build)" >&2; exit 1; }
command -v gnuplot >/dev/null || { echo "tradeoff: gnuplot is needed (apt-get install gnuplot-nox)" >&2; exit 1; }

# name method tolerance kick_dt early_stop seed cost_aware
# ("-cost": the cost-aware proposals, the default since they exist; the settings without it
# are the information-only score the first L = 10 results were made with.)
settings=(
  "best adaptive 0.01 0.025 true 1 false"
  "adaptive-tol2 adaptive 0.02 0.05 true 1 false"
  "adaptive-tol2-s2 adaptive 0.02 0.05 true 2 false"
  "adaptive-tol2-s3 adaptive 0.02 0.05 true 3 false"
  "adaptive-tol5 adaptive 0.05 0.05 true 1 false"
  "adaptive-tol5-s2 adaptive 0.05 0.05 true 2 false"
  "adaptive-tol2-noearly adaptive 0.02 0.05 false 1 false"
  "adaptive-tol2-kick0.1 adaptive 0.02 0.1 true 1 false"
  "adaptive-tol2-kick0.2 adaptive 0.02 0.2 true 1 false"
  "adaptive-tol2-cost adaptive 0.02 0.05 true 1 true"
  "adaptive-tol5-cost adaptive 0.05 0.05 true 1 true"
  "bisection-tol2 bisection 0.02 0.05 true 1 false"
  "bisection-tol2-s2 bisection 0.02 0.05 true 2 false"
  "bisection-tol5 bisection 0.05 0.05 true 1 false"
  "bisection-tol2-noearly bisection 0.02 0.05 false 1 false"
)

for L in $L_LIST; do
  for s in "${settings[@]}"; do
    read -r name method tol kick early seed cost <<<"$s"
    cost="${COST_AWARE:-$cost}"
    if [ -n "$SETTINGS" ] && [[ " $SETTINGS " != *" $name "* ]]; then continue; fi
    res="$out/runs/L${L}_${name}.json"
    [ -f "$res" ] && continue
    point="$out/runs/L${L}_${name}.point.json"
    guess=$(awk -v L="$L" 'BEGIN { printf "%.4g", 12 / L }')
    printf '{"L": %s, "h": 5, "E_cb": 0.375, "s_cb": 0.0625, "t_max": %s, "kick_dt": %s, "seed": %s, "tolerance": %s, "cpu_budget_s": 3600, "F_guess": %s, "method": "%s", "early_stop": %s, "cost_aware": %s}\n' \
      "$L" "$T_MAX" "$kick" "$seed" "$tol" "$guess" "$method" "$early" "$cost" > "$point"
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
    L = int(L) if float(L).is_integer() else L
    name = os.path.basename(f)[len("L%g_" % L):-len(".json")]
    rows.append(dict(L=L, setting=name, method=r["method"], tolerance=r["tolerance"],
                     kick_dt=r["point"]["kick_dt"], early_stop=r["early_stop"], seed=r["point"]["seed"],
                     cost_aware=r.get("cost_aware", False),
                     F_ex=r["F_ex"], lo=r["interval"][0], hi=r["interval"][1], w=r["w"],
                     runs=len(r["runs"]), undecided=r["undecided"], cpu_s=r["cpu_s"], wall_s=r["wall_s"],
                     stop_reason=r["stop_reason"]))
    # F_ex at the observation times t_max, 2 t_max, 4 t_max (results made before threshold
    # wrote them have none: empty columns).
    by_T = {round(hz["T"] / r["point"]["t_max"]): hz for hz in (r.get("observation_time") or {}).get("horizons", [])}
    for k in (1, 2, 4):
        hz = by_T.get(k, {})
        rows[-1]["F_ex_L_%dT" % k] = hz["F_ex"] * L if hz.get("F_ex") else ""
        rows[-1]["undecided_%dT" % k] = hz.get("undecided", "")
# The most accurate setting at each L: "best" where it was run, else the adaptive estimate
# with the narrowest interval (the CSV's best_setting column says which).
best, best_name = {}, {}
for row in rows:
    if row["setting"] == "best":
        best[row["L"]], best_name[row["L"]] = row["F_ex"], "best"
for row in sorted(rows, key=lambda r: (r["hi"] - r["lo"]) / r["F_ex"] if r["F_ex"] > 0 else 1e9):
    if row["method"] == "adaptive" and row["L"] not in best:
        best[row["L"]], best_name[row["L"]] = row["F_ex"], row["setting"]
with open(os.path.join(out, "tradeoff.csv"), "w") as f:
    cols = ["L", "setting", "method", "tolerance", "kick_dt", "early_stop", "seed", "F_ex", "lo", "hi", "w",
            "F_ex_L", "rel_error_vs_best", "rel_half_width", "runs", "undecided", "cpu_s", "wall_s", "stop_reason",
            "cost_aware", "best_setting", "F_ex_L_1T", "undecided_1T", "F_ex_L_2T", "undecided_2T",
            "F_ex_L_4T", "undecided_4T"]
    f.write(",".join(cols) + "\n")
    for row in rows:
        row["F_ex_L"] = row["F_ex"] * row["L"]
        b = best.get(row["L"])
        row["rel_error_vs_best"] = abs(row["F_ex"] / b - 1) if b else float("nan")
        row["best_setting"] = best_name.get(row["L"], "")
        row["rel_half_width"] = (row["hi"] - row["lo"]) / 2 / row["F_ex"] if row["F_ex"] > 0 else float("nan")
        f.write(",".join(str(row[c]) for c in cols) + "\n")
print("tradeoff: wrote", os.path.join(out, "tradeoff.csv"), "with", len(rows), "rows")
PY

Ls=$(awk -F, 'NR>1 { print $1 }' "$out/tradeoff.csv" | sort -n -u | tr '\n' ' ')
# Columns: 1 L, 2 setting, 3 method, 13 rel_error_vs_best, 17 cpu_s, 20 cost_aware, 21 best_setting.
gnuplot -e "csv='$out/tradeoff.csv'; png='$out/tradeoff.png'; Ls='$Ls'" - <<'GP'
set terminal pngcairo size 1000,650 noenhanced
set output png
set datafile separator ","
set logscale xy
set xlabel "CPU seconds for the estimate"
set ylabel "|F_ex L / F_ex L (most accurate setting at that L) - 1|"
set title "F_ex at h = 5, E_cb = 3/8, s_cb = 1/16: cost against error (errors below 1e-4 drawn at 1e-4)"
set key outside right
set grid
sel(L, m, c) = sprintf("< awk -F, 'NR>1 && $1==%s && $2!=$21 && $3==\"%s\" && (\"%s\"==\"\" || $20==\"%s\")' %s", L, m, c, c, csv)
err(x) = x > 1e-4 ? x : 1e-4
plot for [i=1:words(Ls)] sel(word(Ls, i), "adaptive", "False") using 17:(err($13)) with points pt 6 ps 1.5 lc i title sprintf("L = %s adaptive", word(Ls, i)), \
     for [i=1:words(Ls)] sel(word(Ls, i), "adaptive", "True") using 17:(err($13)) with points pt 7 ps 1.5 lc i title sprintf("L = %s adaptive, cost-aware", word(Ls, i)), \
     for [i=1:words(Ls)] sel(word(Ls, i), "bisection", "") using 17:(err($13)) with points pt 5 ps 1.5 lc i title sprintf("L = %s bisection", word(Ls, i)), \
     sprintf("< awk -F, 'NR>1 && $2!=$21' %s", csv) using 17:(err($13)):2 with labels offset 0,1 font ",7" notitle
GP
echo "tradeoff: wrote $out/tradeoff.png"
