#!/usr/bin/env bash
# Every study spec shipped in studies/ (each JSON file there with a "grid", results aside) is
# accepted by `wetsweep submit`, the same validation as the API's: a spec that a release ships
# and that a user cannot submit is a defect. Also checks that the check can fail: a copy with
# an unknown protocol key is refused, naming the key.
#
#   shipped_specs_test.sh WETSWEEP SOURCE_DIR
set -euo pipefail
bin=${1:?usage: shipped_specs_test.sh WETSWEEP SOURCE_DIR}
src=${2:?usage: shipped_specs_test.sh WETSWEEP SOURCE_DIR}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
n=0 bad=0
while IFS= read -r -d '' f; do
  grep -q '"grid"' "$f" || continue
  n=$((n + 1))
  if ! "$bin" submit "$f" --db "$tmp/s.db" >"$tmp/out" 2>&1; then
    echo "FAIL: ${f#"$src"/} is refused: $(cat "$tmp/out")" >&2
    bad=$((bad + 1))
  fi
done < <(find "$src/studies" -name '*.json' -not -path '*/results/*' -not -path '*/results-*/*' \
           -not -name 'study.schema.json' -print0 | sort -z)
[ "$n" -ge 20 ] || { echo "FAIL: only $n specs found under $src/studies" >&2; exit 1; }
[ "$bad" -eq 0 ] || exit 1

python3 - "$src/studies/quick.json" "$tmp/wrong.json" <<'PY'
import json, sys
d = json.load(open(sys.argv[1]))
d["protocol"]["t_maxx"] = 300
json.dump(d, open(sys.argv[2], "w"))
PY
if "$bin" submit "$tmp/wrong.json" --db "$tmp/s.db" >"$tmp/out" 2>&1; then
  echo "FAIL: a spec with an unknown protocol key was accepted" >&2; exit 1
fi
grep -q "t_maxx" "$tmp/out" || { echo "FAIL: the refusal does not name the key: $(cat "$tmp/out")" >&2; exit 1; }
echo "shipped specs: $n accepted"
