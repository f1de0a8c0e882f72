#!/usr/bin/env bash
# The project's test command: installs what is missing (scripts/setup.sh, idempotent), then
# configures (Release, Ninja) into build/, builds, and runs every test. Exits non-zero if the
# set-up, configuring, building or any test fails. WETSWEEP_SKIP_SETUP=1 skips the set-up.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
[ "${WETSWEEP_SKIP_SETUP:-0}" = 1 ] || bash scripts/setup.sh

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j 2
cd build
ctest --output-on-failure -j2 --no-tests=error
