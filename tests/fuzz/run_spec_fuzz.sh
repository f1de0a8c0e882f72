#!/usr/bin/env bash
# Fuzzes the study-spec parser (orchestrator/spec/spec.cpp) with libFuzzer under AddressSanitizer
# and UndefinedBehaviorSanitizer for a bounded time. Exits non-zero when the fuzzer finds a
# crash, a leak, undefined behaviour, a broken invariant (tests/fuzz/spec_fuzz.cpp), a slow
# input or runaway memory; the input that did it is left in OUT_DIR as crash-*, leak-*, ....
#
#   bash tests/fuzz/run_spec_fuzz.sh SOURCE_DIR OUT_DIR [SECONDS]
#
# SECONDS (default 20, or $SPEC_FUZZ_SECONDS) bounds the fuzzing itself. The target is
# compiled with clang++-14 (or $FUZZ_CXX) straight from the sources, only when they changed.
# Seeds: a few specs written below, plus every studies/**/*.json of the tree.
set -euo pipefail

src=${1:?usage: run_spec_fuzz.sh SOURCE_DIR OUT_DIR [SECONDS]}
out=${2:?usage: run_spec_fuzz.sh SOURCE_DIR OUT_DIR [SECONDS]}
seconds=${3:-${SPEC_FUZZ_SECONDS:-20}}
cxx=${FUZZ_CXX:-clang++-14}
src=$(cd "$src" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)

if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "run_spec_fuzz: $cxx not found (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)" >&2
  exit 1
fi

# ---- build (only when a source, a header or this script changed) ------------------------
units=(orchestrator/spec/spec.cpp orchestrator/spec/scene_json.cpp engine/scene.cpp orchestrator/measure/estimator.cpp tests/fuzz/spec_fuzz.cpp)
flags=(-std=c++17 -O1 -gline-tables-only -fno-omit-frame-pointer -fno-math-errno -ffp-contract=off
       -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I"$src")
stamp=$( { echo "$cxx ${flags[*]}"; cat "${BASH_SOURCE[0]}";
           for u in "${units[@]}"; do cat "$src/$u"; done;
           cat "$src"/engine/*.hpp "$src"/orchestrator/*/*.hpp; } | sha256sum | cut -d' ' -f1)
bin="$out/spec_fuzz"
if [ ! -x "$bin" ] || [ "$(cat "$out/spec_fuzz.stamp" 2>/dev/null)" != "$stamp" ]; then
  echo "run_spec_fuzz: compiling $bin"
  t0=$SECONDS
  pids=()
  for u in "${units[@]}"; do
    obj="$out/$(echo "$u" | tr / _).o"
    # -fsanitize=fuzzer at compile time instruments only; main comes from the link below
    "$cxx" "${flags[@]}" -c "$src/$u" -o "$obj" &
    pids+=($!)
    if [ "${#pids[@]}" -ge 2 ]; then wait "${pids[0]}"; pids=("${pids[@]:1}"); fi
  done
  for p in "${pids[@]}"; do wait "$p"; done
  objs=()
  for u in "${units[@]}"; do objs+=("$out/$(echo "$u" | tr / _).o"); done
  "$cxx" "${flags[@]}" "${objs[@]}" -o "$bin"
  echo "$stamp" >"$out/spec_fuzz.stamp"
  echo "run_spec_fuzz: compiled in $((SECONDS - t0)) s"
fi

# ---- seeds and dictionary ---------------------------------------------------------------
seeds="$out/seeds"
corpus="$out/corpus"
rm -rf "$seeds" "$corpus"
mkdir -p "$seeds" "$corpus"
n=0
seed() { n=$((n + 1)); printf '%s' "$1" >"$seeds/inline-$n.json"; }
seed '{"name": "h-section", "priority": 1, "grid": {"L": [10, 15], "h": {"from": 3, "to": 7, "steps": 5}, "E_cb": 0.375, "s_cb": [0.0625]}, "geometry": {"aspect": 2, "H_over_h": 1.5}, "protocol": {"T0_over_Ecb": 40, "t_max": 100, "sample_dt": 0.5, "kick_dt": 0.05, "nl_skin": 0.4, "seed": 1, "tolerance": 0.02, "cpu_budget_s": 600, "max_runs": 200, "method": "adaptive", "F_guess_L": 12, "batch": 2, "early_stop": true}}'
seed '{"name": "pts", "description": "two points", "points": [{"L": 10, "h": 5, "E_cb": 0.375, "s_cb": 0.0625}, {"L": 12, "h": 4}], "protocol": {"method": "bisection", "F_guess": 0.8, "seed": 18446744073709551615}}'
seed '{"name": "linked", "grid": {"L": 10, "h": 4, "s_cb": {"from": 0.03, "to": 0.09, "steps": 4, "scale": "log"}}, "link": {"E_cb": {"ratio": 6, "of": "s_cb"}}, "geometry": {"H": 9}}'
seed '{"name": "hl", "points": [{"L": 10}, {"L": 12, "s_cb": 0.05}], "link": {"h": {"ratio": 0.4, "of": "L"}}}'
seed '{"name": "huge", "grid": {"L": {"from": 10, "to": 20, "steps": 1000000}, "h": {"from": 1, "to": 9, "steps": 1000000}}}'
seed '{"name": "bad", "priority": 2.0, "grid": {"L": "10", "h": [], "F": 1}, "points": [], "protocol": {"seed": -1, "budget": 3}}'
seed '{"name": "dup", "grid": {"L": 10, "h": 4, "h": 5}, "points": [{"L": 1, "L": 2}]}'
seed '{"name": "big", "grid": {"L": 1e308, "h": 123456789012345678901234567890, "E_cb": -0.0}}'
seed '{"name": "small", "grid": {"L": [3, 10], "h": [0.0001, 4]}, "geometry": {"H_over_h": 0.5}, "protocol": {"sample_dt": 1e-6}}'
seed '[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[[]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]]'
seed '"just a string"'
while IFS= read -r -d '' f; do
  n=$((n + 1))
  cp "$f" "$seeds/study-$n.json"
done < <(find "$src/studies" -name '*.json' -size -64k -print0 2>/dev/null)

dict="$out/spec.dict"
{
  for k in name description priority grid points link geometry protocol L h E_cb s_cb from to steps scale \
           linear log ratio of aspect H_over_h H T0_over_Ecb t_max sample_dt kick_dt nl_skin seed tolerance \
           cpu_budget_s max_runs method adaptive bisection F_guess_L F_guess batch early_stop; do
    echo "\"\\\"$k\\\"\""
  done
  for t in '{' '}' '[' ']' ':' ',' 'true' 'false' 'null' '1e308' '-1' '0' '1000000' '0.5' '18446744073709551616'; do
    printf '"%s"\n' "$t"
  done
} >"$dict"

# ---- fuzz -------------------------------------------------------------------------------
echo "run_spec_fuzz: fuzzing for $seconds s ($n seeds)"
cd "$out"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
"$bin" -max_total_time="$seconds" -max_len=4096 -timeout=10 -rss_limit_mb=2048 \
  -dict="$dict" -artifact_prefix="$out/" -print_final_stats=1 "$corpus" "$seeds"
