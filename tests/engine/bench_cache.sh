#!/usr/bin/env bash
# The bench's spun-up scenes start from a checkpoint kept in a cache directory, so that two
# builds are timed from the same bytes. Checks: the first run makes the spin-up (and says its
# cost), the second reads it (no spin-up) and, the engine being deterministic, processes exactly
# the same events; a damaged cache file is refused and made again, with the same events once
# more; an unknown scene is a usage error naming the scenes.
#
#   bench_cache.sh WETSWEEP
set -euo pipefail
bin=${1:?usage: bench_cache.sh WETSWEEP}
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

field() { python3 -c "import json,sys; v=json.load(open('$1'))['flowing'].get('$2'); print('null' if v is None else v)"; }

"$bin" bench --only flowing --cache "$tmp/cache" >"$tmp/a.json"
[ "$(field "$tmp/a.json" spin_up_cpu_s)" != null ] || fail "first run did not report its spin-up"
ls "$tmp"/cache/*.ckpt >/dev/null 2>&1 || fail "no checkpoint kept in the cache"

"$bin" bench --only flowing --cache "$tmp/cache" >"$tmp/b.json"
[ "$(field "$tmp/b.json" spin_up_cpu_s)" = null ] || fail "second run spun up again instead of reading the cache"
[ "$(field "$tmp/a.json" events)" = "$(field "$tmp/b.json" events)" ] ||
  fail "the same checkpoint gave $(field "$tmp/a.json" events) and $(field "$tmp/b.json" events) events"
[ "$(field "$tmp/b.json" E_y_star_per_particle)" = "$(field "$tmp/a.json" E_y_star_per_particle)" ] ||
  fail "the same checkpoint ended in another state"

ckpt=$(ls "$tmp"/cache/*.ckpt)
printf 'damaged' | dd of="$ckpt" bs=1 seek=100 conv=notrunc status=none
"$bin" bench --only flowing --cache "$tmp/cache" >"$tmp/c.json"
[ "$(field "$tmp/c.json" spin_up_cpu_s)" != null ] || fail "a damaged cache file was used"
[ "$(field "$tmp/c.json" events)" = "$(field "$tmp/a.json" events)" ] || fail "the spin-up made again differs"

if "$bin" bench --only flowin >"$tmp/out" 2>"$tmp/err"; then fail "an unknown scene was accepted"; fi
grep -q "flowing_large" "$tmp/err" || fail "the usage error does not name the scenes: $(cat "$tmp/err")"
echo "bench cache: ok ($(field "$tmp/a.json" events) events from the cached spin-up)"
