#!/usr/bin/env bash
# Coverage of F_ex's 95% intervals on real data (issue 15, "intervals that say what they mean"):
# one point, ten independent study seeds, each estimated by `wetsweep threshold` exactly as the
# daemon would (section (a)'s protocol: h = 5, E_cb = 3/8, s_cb = 1/16, t_max 300, tolerance 3%,
# batch 2). analyse.py then counts how many intervals hold the seeds' mean.
#
#   studies/coverage/run.sh OUT_DIR L [SEED...]   (default seeds 101..110; the binary: $WETSWEEP,
#                                                  default build/wetsweep)
# Re-running skips the seeds already done.
set -euo pipefail
out=$1 L=$2; shift 2
seeds=${*:-101 102 103 104 105 106 107 108 109 110}
bin=${WETSWEEP:-build/wetsweep}
mkdir -p "$out"
for s in $seeds; do
  res="$out/L${L}_res_$s.json"
  [ -f "$res" ] && continue
  pt="$out/L${L}_point_$s.json"
  echo "{\"L\": $L, \"h\": 5, \"E_cb\": 0.375, \"s_cb\": 0.0625, \"t_max\": 300, \"tolerance\": 0.03, \"batch\": 2, \"seed\": $s, \"F_guess_L\": 12.6, \"max_runs\": 60}" > "$pt"
  "$bin" threshold "$pt" --out "$res.part" --jobs 1 2> "$out/L${L}_log_$s.txt"
  mv "$res.part" "$res"
  echo "L = $L seed $s done"
done
