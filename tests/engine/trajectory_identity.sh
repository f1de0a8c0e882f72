#!/usr/bin/env bash
# Trajectory identity of the engine: runs fixed scenes and prints, per scene, a digest of what
# the run produced (result.json's counters, ledger, series and profiles, the final state of every
# particle read from the end-of-run checkpoint, and for the hard spheres the bench's event counts
# and temperature).
# A speed change that keeps engine version 3 must leave every digest unchanged, bit for bit.
#
#   trajectory_identity.sh WETSWEEP                # compare with trajectory_identity.expected
#   trajectory_identity.sh WETSWEEP --print        # print the digests (to record a new file)
#
# The expected digests were printed by the engine-3 binary (the flat list region and kick_dt 0.1;
# engine 2's were printed at commit 7b451ac) on x86-64, Debian 12, g++ 12, glibc's cos, when the
# version was bumped (the flow frame's three lines, flow_L20, flowslide_L10 and flowresumed_L10,
# by the commit that added the frame), not by the code under a later test; another libm or compiler may
# round differently and then fails here, as its runs would differ from the stored ones.
set -euo pipefail
bin=${1:?usage: trajectory_identity.sh WETSWEEP [--print]}
mode=${2:-compare}
here=$(cd "$(dirname "$0")" && pwd)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

# name and scene: free and forced beds at L = 10 and 20 (hot starts: thousands of ruptures),
# an arrested forced bed, the uniform field, a longer kick step and a resumed run.
scenes=(
  'free_L10 {"L": 10, "h": 5, "F": 0, "t_max": 30, "seed": 1}'
  'forced_L10 {"L": 10, "h": 5, "F": 0.7, "t_max": 30, "seed": 3}'
  'arrested_L10 {"L": 10, "h": 4, "F": 0.9, "t_max": 20, "seed": 5}'
  'forced_L20 {"L": 20, "h": 5, "F": 0.7, "t_max": 8, "seed": 1}'
  'uniform_L10 {"L": 10, "h": 5, "F": 0.5, "field": "uniform", "t_max": 10, "seed": 2}'
  'kick02_L10 {"L": 10, "h": 5, "F": 1.3, "kick_dt": 0.2, "t_max": 10, "seed": 4}'
  'flow_L20 {"L": 20, "h": 5, "F": 0.85, "t_max": 8, "seed": 2, "list_frame": "flow"}'
  'flowslide_L10 {"L": 10, "h": 4, "F": 1.5, "field": "uniform", "t_max": 10, "seed": 6, "list_frame": "flow"}'
)

# sha256 of the particle array of a checkpoint (format 3, or 4: the flow frame's, which only
# appends to 3): x, y, z, t, vx, vy, vz, count of every particle, and the engine time. Padding
# bytes elsewhere in the file are not deterministic.
state_digest() {
  python3 - "$1" <<'EOF'
import hashlib, struct, sys
b = open(sys.argv[1], 'rb').read()
assert b[:8] == b'WETSWCK\0', 'not a checkpoint'
(version,) = struct.unpack_from('<I', b, 8)
assert version in (3, 4), f'checkpoint format {version}: this script reads 3 and 4'
at = 8 + 4 + 8
(meta_len,) = struct.unpack_from('<Q', b, at)
at += 8 + meta_len + 128          # meta, then EngineConfig (128 bytes)
h = hashlib.sha256(b[at:at + 8])  # now_
at += 8
(n,) = struct.unpack_from('<Q', b, at)
at += 8
for i in range(n):                # Particle: 7 doubles, count, pad (64 bytes)
    h.update(b[at + 64 * i: at + 64 * i + 60])
print(h.hexdigest()[:32])
EOF
}

result_digest() {
  python3 - "$1" <<'EOF'
import hashlib, json, sys
r = json.load(open(sys.argv[1]))
# what the engine produced; the service's own fields (scene echo, summaries) may gain keys
keep = {k: r[k] for k in ('counters', 'ledger', 'series', 'profiles', 't_end')}
print(hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:32])
EOF
}

out="$tmp/digests"
: >"$out"
for entry in "${scenes[@]}"; do
  name=${entry%% *}
  echo "${entry#* }" >"$tmp/$name.json"
  "$bin" run "$tmp/$name.json" --out "$tmp/$name.result.json" --checkpoint "$tmp/$name.ck" >/dev/null 2>&1
  echo "$name result $(result_digest "$tmp/$name.result.json") state $(state_digest "$tmp/$name.ck")" >>"$out"
done
# a run resumed half way from its checkpoint must end where the uninterrupted one did
echo '{"L": 10, "h": 5, "F": 0.7, "t_max": 12, "seed": 3}' >"$tmp/resume.json"
"$bin" run "$tmp/resume.json" --out "$tmp/half.json" --t-max 6 --checkpoint "$tmp/resume.ck" >/dev/null 2>&1
"$bin" run "$tmp/resume.json" --out "$tmp/resumed.json" --resume "$tmp/resume.ck" --checkpoint "$tmp/resumed.ck" >/dev/null 2>&1
echo "resumed_L10 result $(result_digest "$tmp/resumed.json") state $(state_digest "$tmp/resumed.ck")" >>"$out"
# the same in the flow frame, whose checkpoint also holds the frame
echo '{"L": 10, "h": 5, "F": 1.3, "t_max": 12, "seed": 3, "list_frame": "flow"}' >"$tmp/fresume.json"
"$bin" run "$tmp/fresume.json" --out "$tmp/fhalf.json" --t-max 6 --checkpoint "$tmp/fresume.ck" >/dev/null 2>&1
"$bin" run "$tmp/fresume.json" --out "$tmp/fresumed.json" --resume "$tmp/fresume.ck" --checkpoint "$tmp/fresumed.ck" >/dev/null 2>&1
echo "flowresumed_L10 result $(result_digest "$tmp/fresumed.json") state $(state_digest "$tmp/fresumed.ck")" >>"$out"
# hard spheres (periodic cube, no gravity): the bench's figures that do not depend on timing
"$bin" bench --only hardspheres --events 300000 >"$tmp/hs.json"
python3 - "$tmp/hs.json" >>"$out" <<'EOF'
import hashlib, json, sys
h = json.load(open(sys.argv[1]))['hardspheres']
keep = {k: h[k] for k in ('N', 'events', 'temperature', 'mean_list_length', 'stale_per_event', 'rebuilds_per_event')}
print('hardspheres bench', hashlib.sha256(json.dumps(keep, sort_keys=True).encode()).hexdigest()[:32], 'events', h['events'])
EOF

if [ "$mode" = --print ]; then
  cat "$out"
  exit 0
fi
if diff -u "$here/trajectory_identity.expected" "$out"; then
  echo "trajectory identity: $(wc -l <"$out") scenes bit for bit as engine 3 recorded them"
else
  echo "trajectory identity FAILED: the engine's trajectories differ from engine 3's recorded ones (lines above)" >&2
  exit 1
fi
