#!/usr/bin/env bash
# Fuzzes the archive reader and import (orchestrator/store/archive.cpp; target
# tests/fuzz/archive_fuzz.cpp) with libFuzzer under AddressSanitizer and
# UndefinedBehaviorSanitizer for a bounded time, as run_spec_fuzz.sh does the spec parser. Exits
# non-zero when the fuzzer finds a crash, a leak, undefined behaviour, a broken invariant, a slow
# input or runaway memory; the input that did it is left in OUT_DIR as crash-*, leak-*, ....
#
#   bash tests/fuzz/run_archive_fuzz.sh SOURCE_DIR OUT_DIR [SECONDS]
#
# SECONDS (default 60, or $ARCHIVE_FUZZ_SECONDS) bounds the fuzzing itself. Compiled with
# clang++-14 (or $FUZZ_CXX) straight from the sources, only when they changed. Seeds: the
# hand-made archives of tests/fuzz/archive_regressions (issue 29's crashing and refused inputs,
# kept), and the committed studies/results/archives/*.wsa: whole (their first -max_len bytes)
# and, as content to pack, one study of each with a point, a run and its link (python3).
set -euo pipefail

src=${1:?usage: run_archive_fuzz.sh SOURCE_DIR OUT_DIR [SECONDS]}
out=${2:?usage: run_archive_fuzz.sh SOURCE_DIR OUT_DIR [SECONDS]}
seconds=${3:-${ARCHIVE_FUZZ_SECONDS:-60}}
cxx=${FUZZ_CXX:-clang++-14}
src=$(cd "$src" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)

if ! command -v "$cxx" >/dev/null 2>&1; then
  echo "run_archive_fuzz: $cxx not found (scripts/setup.sh installs clang-14 and libclang-rt-14-dev)" >&2
  exit 1
fi

# ---- build (only when a source, a header or this script changed) ------------------------
units=(orchestrator/store/archive.cpp orchestrator/store/store.cpp orchestrator/store/states.cpp orchestrator/measure/outcome.cpp orchestrator/measure/ey_star_criterion.cpp orchestrator/spec/spec.cpp
       orchestrator/spec/scene_json.cpp orchestrator/spec/point_json.cpp engine/scene.cpp
       orchestrator/measure/estimator.cpp tests/fuzz/archive_fuzz.cpp)
mkdir -p "$out/generated"
# the schema compiled in, as CMake makes it (orchestrator/store/schema.sql.hpp.in)
python3 - "$src/orchestrator/store/schema.sql.hpp.in" "$src/orchestrator/store/schema.sql" "$out/generated/schema_sql.hpp" <<'PY'
import sys
t = open(sys.argv[1]).read().replace("@WETSWEEP_SCHEMA_SQL@", open(sys.argv[2]).read())
open(sys.argv[3], "w").write(t)
PY
flags=(-std=c++17 -O1 -gline-tables-only -fno-omit-frame-pointer -fno-math-errno -ffp-contract=off
       -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -I"$src" -I"$out/generated"
       '-DWETSWEEP_VERSION="0.1.0"' -DSPDLOG_COMPILED_LIB -DSPDLOG_SHARED_LIB -DSPDLOG_FMT_EXTERNAL -DFMT_SHARED)
libs=(-lsqlite3 -llzma -lcrypto -lspdlog -lfmt)
stamp=$( { echo "$cxx ${flags[*]} ${libs[*]}"; cat "${BASH_SOURCE[0]}";
           for u in "${units[@]}"; do cat "$src/$u"; done; cat "$src/orchestrator/store/schema.sql";
           cat "$src"/engine/*.hpp "$src"/orchestrator/*/*.hpp; } | sha256sum | cut -d' ' -f1)
bin="$out/archive_fuzz"
if [ ! -x "$bin" ] || [ "$(cat "$out/archive_fuzz.stamp" 2>/dev/null)" != "$stamp" ]; then
  echo "run_archive_fuzz: compiling $bin"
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
  "$cxx" "${flags[@]}" "${objs[@]}" "${libs[@]}" -o "$bin"
  echo "$stamp" >"$out/archive_fuzz.stamp"
  echo "run_archive_fuzz: compiled in $((SECONDS - t0)) s"
fi

# ---- seeds ------------------------------------------------------------------------------
# An input's first byte: even, the rest is an archive's bytes; odd, an archive's content.
seeds="$out/seeds"
corpus="$out/corpus"
rm -rf "$seeds" "$corpus"
mkdir -p "$seeds" "$corpus"
python3 - "$src" "$seeds" <<'PY'
import glob, json, lzma, os, struct, sys
src, seeds = sys.argv[1], sys.argv[2]
def content(b):
    n = struct.unpack("<H", b[16:18])[0]
    xz = struct.unpack("<Q", b[26 + n:34 + n])[0]
    return json.loads(lzma.decompress(b[34 + n:34 + n + xz]))
for f in sorted(glob.glob(os.path.join(src, "tests/fuzz/archive_regressions/*.wsa"))):
    b = open(f, "rb").read()
    name = os.path.basename(f)
    open(os.path.join(seeds, "raw-" + name), "wb").write(b"\0" + b)
    if name != "claims-512MiB.wsa":
        # a million levels do not fit -max_len: 100 (beyond the 64 allowed) stand for them
        text = json.dumps(content(b)).replace("[" * 1000000 + "]" * 1000000, "[" * 100 + "]" * 100)
        open(os.path.join(seeds, "content-" + name), "wb").write(b"\1" + text.encode())
for f in sorted(glob.glob(os.path.join(src, "studies/results/archives/*.wsa"))):
    b = open(f, "rb").read()
    name = os.path.basename(f)
    open(os.path.join(seeds, "raw-" + name), "wb").write(b"\0" + b[:65536])
    p = content(b)
    for s in p["studies"][:3]:
        pts = [x for x in p["points"] if x["study_id"] == s["id"]][:1]
        links = [l for l in p["links"] if pts and l["point_id"] == pts[0]["id"]][:1]
        runs = [r for r in p["runs"] if links and r["id"] == links[0]["run_id"]]
        for r in runs:  # a few samples of the series are enough
            if r.get("series_json"):
                r["series_json"] = json.dumps({k: v[:4] for k, v in json.loads(r["series_json"]).items()})
        q = {k: v for k, v in p.items() if k not in ("studies", "points", "runs", "links", "base", "base_runs",
                                                      "base_studies", "base_points")}
        q.update(format_version=1, studies=[s], points=pts, runs=runs, links=[l for l in links if runs])
        open(os.path.join(seeds, "content-%s-%d" % (name, s["id"])), "wb").write(b"\1" + json.dumps(q, sort_keys=True).encode())
PY
n=$(ls "$seeds" | wc -l)

# ---- fuzz -------------------------------------------------------------------------------
echo "run_archive_fuzz: fuzzing for $seconds s ($n seeds)"
cd "$out"
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1}
export UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}
"$bin" -max_total_time="$seconds" -max_len=65537 -timeout=20 -rss_limit_mb=2048 \
  -artifact_prefix="$out/" -print_final_stats=1 "$corpus" "$seeds"
