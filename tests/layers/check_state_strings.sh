#!/usr/bin/env bash
# States are types (orchestrator/store/states.hpp; the ceiling flag: CeilingFlag of
# orchestrator/views/ceiling_view.hpp): outside the conversion functions no C++ code compares a
# status, a verdict or a ceiling flag with its word. This greps the sources for such a comparison
# (`status == "done"`, `outcome != "undecided"`, `"failed" == x.status`, ...); SQL text and the
# JSON of the API (compared in tests) are boundaries and are not C++ comparisons of a state.
# Usage: check_state_strings.sh SOURCE_DIR [--self-test]
set -euo pipefail
src=${1:?usage: check_state_strings.sh SOURCE_DIR [--self-test]}
words='queued|running|complete|failed|canceled|done|flowing|arrested|undecided|near_F_ex|stray|touched'
pattern="(status|outcome|outcome_rho|was|flag)[[:space:]]*(==|!=)[[:space:]]*\"($words)\"|\"($words)\"[[:space:]]*(==|!=)[[:space:]]*[A-Za-z_]"

scan() {
  grep -rnE "$pattern" --include='*.cpp' --include='*.hpp' "$@" 2>/dev/null |
    grep -v 'orchestrator/store/states.cpp' | grep -v 'orchestrator/measure/outcome.cpp' || true
}

if [ "${2:-}" = --self-test ]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  printf 'bool f(const R& r) { return r.status == "done"; }\n' > "$tmp/bad.cpp"
  [ -n "$(scan "$tmp")" ] || { echo "self-test: a string comparison of a state was not found" >&2; exit 1; }
fi

out=$(scan "$src/engine" "$src/orchestrator" "$src/server" "$src/app")
if [ -n "$out" ]; then
  echo "states compared as strings (use the enums of orchestrator/store/states.hpp, CeilingFlag of orchestrator/views/ceiling_view.hpp):" >&2
  echo "$out" >&2
  exit 1
fi
echo "states: no string comparison of a state outside the conversion functions"
