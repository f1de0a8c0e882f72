#!/usr/bin/env bash
# Stops the single-node Slurm cluster that scripts/slurm_up.sh started in DIR (argument, else
# $WETSWEEP_SLURM_DIR, else /tmp/wetsweep-slurm): cancels the jobs still queued, then stops the
# daemons listed in DIR/pids by their PIDs (TERM, then KILL after 10 s). A zombie counts as
# dead. A munged that slurm_up.sh found running is not in DIR/pids and is left alone.
# Idempotent: with nothing running it does nothing. The directory itself is kept (logs).
set -euo pipefail

DIR=${1:-${WETSWEEP_SLURM_DIR:-/tmp/wetsweep-slurm}}
PIDS=$DIR/pids
say() { echo "slurm_down: $*" >&2; }

alive() {  # alive PID NAME (as in slurm_up.sh)
    local pid=$1 name=$2 stat comm
    [[ "$pid" =~ ^[0-9]+$ ]] || return 1
    stat=$(cat "/proc/$pid/stat" 2>/dev/null) || return 1
    stat=${stat##*) }
    [ "${stat%% *}" != Z ] && [ "${stat%% *}" != X ] || return 1
    comm=$(cat "/proc/$pid/comm" 2>/dev/null) || return 1
    [ "$comm" = "$name" ]
}
recorded() { [ -f "$PIDS" ] && awk -v n="$1" '$1 == n { p = $2 } END { if (p != "") print p }' "$PIDS"; }

if [ ! -f "$PIDS" ]; then
    say "nothing recorded in $DIR; nothing to stop"
    exit 0
fi

ctld=$(recorded slurmctld || true)
if alive "$ctld" slurmctld && [ -f "$DIR/slurm.conf" ]; then
    # Jobs left running would outlive slurmd (their slurmstepd stays); cancel them first.
    jobs=$(SLURM_CONF=$DIR/slurm.conf timeout 10 squeue -h -o '%A' 2>/dev/null || true)
    if [ -n "$jobs" ]; then
        say "canceling $(echo "$jobs" | wc -l) job(s)"
        # shellcheck disable=SC2086
        SLURM_CONF=$DIR/slurm.conf timeout 10 scancel $jobs 2>/dev/null || true
        for _ in $(seq 30); do
            [ -z "$(SLURM_CONF=$DIR/slurm.conf timeout 5 squeue -h -o '%A' -t running,completing 2>/dev/null || true)" ] && break
            sleep 0.5
        done
    fi
fi

stopped=()
for name in slurmd slurmctld munged; do
    pid=$(recorded "$name" || true)
    [ -n "$pid" ] || continue
    if alive "$pid" "$name"; then
        kill -TERM "$pid" 2>/dev/null || true
        for _ in $(seq 50); do alive "$pid" "$name" || break; sleep 0.2; done
        if alive "$pid" "$name"; then
            say "$name ($pid) ignored TERM; killing it"
            kill -KILL "$pid" 2>/dev/null || true
            for _ in $(seq 25); do alive "$pid" "$name" || break; sleep 0.2; done
        fi
        alive "$pid" "$name" && say "warning: $name ($pid) is still alive"
        stopped+=("$name $pid")
    fi
done
rm -f "$PIDS"
if [ "${#stopped[@]}" -gt 0 ]; then say "stopped: ${stopped[*]}"; else say "nothing was running"; fi
