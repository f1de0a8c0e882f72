#!/usr/bin/env bash
# The layers of the build, checked on the sources: every #include "X/..." of a project header
# in a folder must name that folder or one below it (orchestrator/README.md). The static
# libraries of CMakeLists.txt link in the same order, but a header-only use across layers would
# not fail to link: this check makes a wrong-way include fail CI whatever it uses.
# Usage: check_includes.sh SOURCE_DIR [--self-test]
set -euo pipefail
src=${1:?usage: check_includes.sh SOURCE_DIR [--self-test]}

# Each folder and the folders its files may include (itself included).
declare -A allowed=(
  [engine]="engine"
  [orchestrator/measure]="engine orchestrator/measure"
  [orchestrator/util]="orchestrator/util"
  [orchestrator/spec]="engine orchestrator/measure orchestrator/util orchestrator/spec"
  [orchestrator/store]="engine orchestrator/measure orchestrator/util orchestrator/spec orchestrator/store"
  [orchestrator/run]="engine orchestrator/measure orchestrator/util orchestrator/spec orchestrator/store orchestrator/run"
  [orchestrator/executors]="engine orchestrator/measure orchestrator/util orchestrator/spec orchestrator/store orchestrator/run orchestrator/executors"
  [orchestrator/point]="engine orchestrator/measure orchestrator/util orchestrator/spec orchestrator/store orchestrator/run orchestrator/point"
  [orchestrator/daemon]="engine orchestrator/measure orchestrator/util orchestrator/spec orchestrator/store orchestrator/run orchestrator/executors orchestrator/point orchestrator/daemon"
  [orchestrator/views]="engine orchestrator/measure orchestrator/util orchestrator/spec orchestrator/store orchestrator/run orchestrator/point orchestrator/views"
  [server]="engine orchestrator server"
  [app]="engine orchestrator server app"
)

# Prints "file: includes X" for each include of a project header that its folder may not make.
violations() {
  local root=$1 dir
  for dir in "${!allowed[@]}"; do
    [ -d "$root/$dir" ] || continue
    while IFS= read -r -d '' f; do
      while IFS= read -r inc; do
        local ok=0 a
        for a in ${allowed[$dir]}; do
          case "$inc" in "$a"/*) ok=1 ;; esac
        done
        case "$inc" in engine/* | orchestrator/* | server/* | app/*) ;; *) ok=1 ;; esac  # system, generated
        [ $ok = 1 ] || echo "${f#"$root"/}: includes $inc"
      done < <(sed -n 's/^[[:space:]]*#[[:space:]]*include[[:space:]]*"\([^"]*\)".*/\1/p' "$f")
    done < <(find "$root/$dir" -maxdepth 2 -name '*.[ch]pp' -print0)
  done
}

if [ "${2:-}" = --self-test ]; then
  # The check itself can fail: a store header that reaches up into the daemon is caught.
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  mkdir -p "$tmp/orchestrator/store" "$tmp/orchestrator/daemon"
  printf '#include "orchestrator/daemon/daemon.hpp"\n' > "$tmp/orchestrator/store/bad.hpp"
  printf '#include "orchestrator/store/store.hpp"\n' > "$tmp/orchestrator/daemon/good.cpp"
  out=$(violations "$tmp")
  [ "$out" = "orchestrator/store/bad.hpp: includes orchestrator/daemon/daemon.hpp" ] || {
    echo "self-test: expected one violation in bad.hpp, got: '$out'" >&2
    exit 1
  }
fi

out=$(violations "$src" | sort)
if [ -n "$out" ]; then
  echo "includes across the layers in the wrong direction:" >&2
  echo "$out" >&2
  exit 1
fi
echo "layers: every include goes down (${#allowed[@]} folders checked)"
