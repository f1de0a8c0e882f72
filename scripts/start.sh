#!/usr/bin/env bash
# The main job: builds wetsweep and the web page, starts the daemon on ./wetsweep.db
# (http://127.0.0.1:8080, 2 workers by default), and submits studies/quick.json unless a
# study of that name is already in the store. The daemon runs in the foreground: Ctrl-C
# stops it; started again, it resumes where it was (runs in flight go on from their
# checkpoints). Environment: WETSWEEP_DB, WETSWEEP_PORT, WETSWEEP_WORKERS, WETSWEEP_SPEC.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
root=$(pwd)
db=${WETSWEEP_DB:-$root/wetsweep.db}
port=${WETSWEEP_PORT:-8080}
workers=${WETSWEEP_WORKERS:-$(nproc)}
spec=${WETSWEEP_SPEC:-$root/studies/quick.json}

if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build build -j 2 --target wetsweep
bash web/build.sh

build/wetsweep serve --db "$db" --port "$port" --workers "$workers" --web "$root/web/dist" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon' INT TERM
base="http://127.0.0.1:$port"
for _ in $(seq 1 100); do
  curl -sf "$base/healthz" >/dev/null && break
  kill -0 $daemon 2>/dev/null || { echo "start: the daemon did not start" >&2; exit 1; }
  sleep 0.1
done
name=$(python3 -c 'import json,sys; print(json.load(open(sys.argv[1]))["name"])' "$spec")
if curl -sf "$base/api/studies" | python3 -c 'import json,sys; sys.exit(0 if any(s["name"] == sys.argv[1] for s in json.load(sys.stdin)["studies"]) else 1)' "$name"; then
  echo "start: study '$name' is already in $db"
else
  curl -sf -X POST -H 'Content-Type: application/json' --data-binary @"$spec" "$base/api/studies"
  echo
fi
echo "start: dashboard  $base/"
echo "start: progress   curl -s $base/api/studies | jq"
echo "start: terminal   build/wetsweep status --db $db"
wait $daemon
