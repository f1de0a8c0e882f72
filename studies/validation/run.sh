#!/usr/bin/env bash
# Long reference runs for the validation of the arrest criterion's early calls (issue 15,
# item 6): at each amplitude and seed, the protocol's run (t_max = 300, judged, early stop,
# as the daemon makes it), then the same trajectory continued from its checkpoint to
# t = 2000 without early stop. analyse.py compares the early call with the fate at t = 2000.
#
#   studies/validation/run.sh OUT_DIR L F_ex SEED... (the binary: $WETSWEEP, default build/wetsweep)
# Amplitudes: F_ex x 0.98, 1.02, 0.95, 1.05, 0.90, 1.10 (within 10% of F_ex), nearest first,
# each at every seed before the next; FACTORS="0.99 1.01 ..." sets others. KICK_DT sets the
# scenes' kick_dt (default 0.05, the rounds 5-10 validation's; engine 3's default is 0.1).
# Re-running the script skips finished runs and resumes an interrupted one from its checkpoint.
set -euo pipefail
out=$1 L=$2 fex=$3; shift 3
bin=${WETSWEEP:-build/wetsweep}
mkdir -p "$out"
kick_dt=${KICK_DT:-0.05}
for x in ${FACTORS:-0.98 1.02 0.95 1.05 0.90 1.10}; do
  for seed in "$@"; do
    F=$(python3 -c "print(round($fex * $x, 6))")
    d="$out/L${L}_F${F}_s${seed}"
    mkdir -p "$d"
    # A finished run: its outputs here, or only its summary (analyse.py --write-summaries, committed).
    { [ -f "$d/long.json" ] || [ -f "$d/summary.json" ]; } && continue
    python3 - "$d/scene.json" "$L" "$F" "$seed" "$kick_dt" <<'PY'
import json, sys
path, L, F, seed, kick_dt = sys.argv[1], float(sys.argv[2]), float(sys.argv[3]), int(sys.argv[4]), float(sys.argv[5])
h = 5.0
json.dump({"E_cb": 0.375, "F": F, "H": 1.5 * h, "L": L, "T0_over_Ecb": 40.0, "aspect": 2.0,
           "field": "cosine", "h": h, "kick_dt": kick_dt, "nl_skin": 0.4, "s_cb": 0.0625,
           "sample_dt": 0.5, "seed": seed, "t_max": 300.0}, open(path, "w"))
PY
    [ -f "$d/short.json" ] || "$bin" run "$d/scene.json" --out "$d/short.json" --judge \
        --checkpoint "$d/checkpoint.bin" --checkpoint-every 60
    "$bin" run "$d/scene.json" --out "$d/long.json" --judge --no-early-stop \
        --resume "$d/checkpoint.bin" --t-max 2000 --checkpoint "$d/checkpoint.bin" --checkpoint-every 60
    echo "$d done"
  done
done
