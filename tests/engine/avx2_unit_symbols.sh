#!/usr/bin/env bash
# The object of engine/predict_avx2.cpp (compiled with -mavx2) must define exactly one external
# symbol, pair_loops_avx2: a weak inline function or template instance defined there could be
# the copy the linker keeps for the whole program, and would then run AVX instructions on a
# processor without them. (Calls out of the unit are harmless: their targets are compiled apart.)
set -euo pipefail
obj=${1:?usage: avx2_unit_symbols.sh OBJECT}
defined=$(nm -C --defined-only --extern-only "$obj" | awk '{ $1 = ""; $2 = ""; sub(/^  /, ""); print }')
want='wetsweep::predict::pair_loops_avx2(wetsweep::predict::Frame const&, wetsweep::predict::Choice&)'
if [ "$defined" != "$want" ]; then
  echo "the AVX2 unit defines other external symbols than pair_loops_avx2:" >&2
  echo "$defined" >&2
  exit 1
fi
echo "AVX2 unit: one external symbol, pair_loops_avx2"
