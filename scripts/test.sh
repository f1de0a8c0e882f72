#!/usr/bin/env bash
# The project's test command: configure (Release, Ninja) into build/, build, run every test.
# Exits non-zero if configuring, building or any test fails.
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."

cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release
cmake --build build -j 2
cd build
ctest --output-on-failure -j2 --no-tests=error
