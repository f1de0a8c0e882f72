#!/usr/bin/env bash
# The main job: installs what is missing (scripts/setup.sh, idempotent), builds wetsweep and
# the web page, submits studies/quick.json to state/wetsweep.db unless a study of that name is
# already in it (wetsweep submit --if-absent), and starts the daemon on it
# (http://127.0.0.1:8080, one worker per core by default). The daemon runs in the foreground:
# Ctrl-C stops it; started again, it resumes where it was (runs in flight go on from their
# checkpoints). Environment: WETSWEEP_DB, WETSWEEP_PORT, WETSWEEP_WORKERS, WETSWEEP_SPEC;
# WETSWEEP_SKIP_SETUP=1 skips scripts/setup.sh (a machine set up by other means). The default
# store, its lock file and its runs (state/wetsweep.db, .db.lock, .db.runs/) live in state/,
# which .gitignore ignores, so a checkout stays clean after a run.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ "${WETSWEEP_SKIP_SETUP:-0}" = 1 ] || bash scripts/setup.sh
root=$(pwd)
db=${WETSWEEP_DB:-$root/state/wetsweep.db}
mkdir -p "$(dirname "$db")"
port=${WETSWEEP_PORT:-8080}
workers=${WETSWEEP_WORKERS:-$(nproc)}
spec=${WETSWEEP_SPEC:-$root/studies/quick.json}

if [ ! -f build/CMakeCache.txt ]; then
  cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
fi
cmake --build build -j 2 --target wetsweep
bash web/build.sh

# Before the daemon starts, so that its first pass finds the study; a second start finds it
# stored and says which study it is.
build/wetsweep submit "$spec" --db "$db" --if-absent

build/wetsweep serve --db "$db" --port "$port" --workers "$workers" --web "$root/web/dist" &
daemon=$!
trap 'kill -TERM $daemon 2>/dev/null; wait $daemon' INT TERM
base="http://127.0.0.1:$port"
for _ in $(seq 1 100); do
  curl -sf "$base/healthz" >/dev/null && break
  kill -0 $daemon 2>/dev/null || { echo "start: the daemon did not start" >&2; exit 1; }
  sleep 0.1
done
echo "start: dashboard  $base/"
echo "start: progress   curl -s $base/api/studies | jq"
echo "start: terminal   build/wetsweep status --db $db"
wait $daemon
