#!/usr/bin/env bash
# The Slurm executor against a real cluster: starts a private single-node Slurm with
# scripts/slurm_up.sh (its own directory and ports, so a cluster a developer keeps running in
# the default directory is left alone), runs the SlurmReal.* tests of service_tests with
# WETSWEEP_REAL_SLURM=1, and stops the cluster with scripts/slurm_down.sh whatever happens.
#   bash tests/e2e/slurm_test.sh SOURCE_DIR BUILD_DIR
# Needs root and Debian's slurm-wlm and munge (scripts/setup.sh).
set -euo pipefail
SRC=$(cd "${1:?usage: slurm_test.sh SOURCE_DIR BUILD_DIR}" && pwd)
BUILD=$(cd "${2:?usage: slurm_test.sh SOURCE_DIR BUILD_DIR}" && pwd)
TESTS=${WETSWEEP_SERVICE_TESTS:-$BUILD/tests/service_tests}
export WETSWEEP_SLURM_DIR=${WETSWEEP_SLURM_TEST_DIR:-/tmp/wetsweep-slurm-test}
export WETSWEEP_SLURM_PORT=${WETSWEEP_SLURM_TEST_PORT:-6827}
[ -x "$TESTS" ] || { echo "slurm_test: $TESTS not built" >&2; exit 1; }
[ -x "$BUILD/wetsweep" ] || { echo "slurm_test: $BUILD/wetsweep not built" >&2; exit 1; }

trap 'bash "$SRC/scripts/slurm_down.sh" "$WETSWEEP_SLURM_DIR" || true' EXIT
t0=$(date +%s.%N)
env_lines=$(bash "$SRC/scripts/slurm_up.sh" "$WETSWEEP_SLURM_DIR")
eval "$env_lines"
echo "slurm_test: cluster up in $(awk -v a="$t0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }') s ($SLURM_CONF)"

WETSWEEP_REAL_SLURM=1 WETSWEEP_BIN=$BUILD/wetsweep "$TESTS" --gtest_filter='SlurmReal.*' 2>&1 |
    tee "$WETSWEEP_SLURM_DIR/log/gtest.txt"
rc=${PIPESTATUS[0]}
if [ "$rc" -eq 0 ] && ! grep -q '^\[       OK \] SlurmReal\.' "$WETSWEEP_SLURM_DIR/log/gtest.txt"; then
    echo "slurm_test: no SlurmReal test ran (skipped or missing)" >&2
    rc=1
fi
if [ "$rc" -ne 0 ]; then
    for f in "$WETSWEEP_SLURM_DIR/log/slurmctld.log" "$WETSWEEP_SLURM_DIR/log/slurmd.log"; do
        echo "---- last lines of $f ----" >&2
        tail -n 30 "$f" >&2 || true
    done
fi
exit "$rc"
