#!/usr/bin/env bash
# Starts a single-node Slurm cluster on this machine from Debian's packages (slurm-wlm, munge;
# scripts/setup.sh installs them), without systemd: every daemon is started directly.
#
#   scripts/slurm_up.sh [DIR]          DIR: $WETSWEEP_SLURM_DIR, else /tmp/wetsweep-slurm
#   eval "$(scripts/slurm_up.sh)"      or: scripts/slurm_up.sh && . /tmp/wetsweep-slurm/env
#
# Everything of the cluster lives under DIR: slurm.conf, state/ (controller and node state),
# log/ (slurmctld.log, slurmd.log, jobcomp.txt), run/ (pid files) and pids (the daemons this
# script started, "NAME PID" a line; scripts/slurm_down.sh kills those). On success it prints
#   export SLURM_CONF=DIR/slurm.conf
# on stdout (and writes the same line to DIR/env); everything else goes to stderr.
#
# munged: when a working munged already answers on the default socket it is used as it is (and
# not recorded, so slurm_down.sh leaves it alone); else /run/munge is made, the key is created
# with mungekey when absent, and munged is started as the munge user.
#
# Idempotent: when the daemons recorded in DIR/pids are alive and the node answers, it only
# prints the environment. Returns once sinfo shows the node idle and a trivial batch job
# has run; fails after WETSWEEP_SLURM_TIMEOUT seconds (default 90) with the
# tails of the daemons' logs.
# Environment: WETSWEEP_SLURM_DIR, WETSWEEP_SLURM_PORT (slurmctld's port, default 6817; slurmd
# takes the next one), WETSWEEP_SLURM_TIMEOUT.
set -euo pipefail

DIR=${1:-${WETSWEEP_SLURM_DIR:-/tmp/wetsweep-slurm}}
mkdir -p "$DIR"
DIR=$(cd "$DIR" && pwd -P)
CONF=$DIR/slurm.conf
PIDS=$DIR/pids
PORT=${WETSWEEP_SLURM_PORT:-6817}
TIMEOUT=${WETSWEEP_SLURM_TIMEOUT:-90}
export SLURM_CONF=$CONF
T0=$(date +%s.%N)

say() { echo "slurm_up: $*" >&2; }
elapsed() { awk -v a="$T0" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }'; }

# A process is alive when /proc has it, it is not a zombie (killed daemons linger as zombies
# here, PID 1 does not reap them) and its name is the expected one (a recycled PID is not it).
alive() {  # alive PID NAME
    local pid=$1 name=$2 stat comm
    [[ "$pid" =~ ^[0-9]+$ ]] || return 1
    stat=$(cat "/proc/$pid/stat" 2>/dev/null) || return 1
    stat=${stat##*) }
    [ "${stat%% *}" != Z ] && [ "${stat%% *}" != X ] || return 1
    comm=$(cat "/proc/$pid/comm" 2>/dev/null) || return 1
    [ "$comm" = "$name" ]
}
recorded() {  # recorded NAME: the PID this script recorded for NAME, or nothing
    [ -f "$PIDS" ] && awk -v n="$1" '$1 == n { p = $2 } END { if (p != "") print p }' "$PIDS"
}
record() {  # record NAME PID
    local tmp=$PIDS.tmp
    { [ -f "$PIDS" ] && awk -v n="$1" '$1 != n' "$PIDS"; echo "$1 $2"; } >"$tmp"
    mv "$tmp" "$PIDS"
}
print_env() {
    echo "export SLURM_CONF=$CONF" >"$DIR/env"
    echo "export SLURM_CONF=$CONF"
}
tails() {
    local f
    for f in "$DIR/log/slurmctld.log" "$DIR/log/slurmd.log" /var/log/munge/munged.log; do
        [ -f "$f" ] || continue
        echo "---- last lines of $f ----" >&2
        tail -n 25 "$f" >&2
    done
}
fail() {
    say "error: $*"
    tails
    exit 1
}
node_state() { timeout 10 sinfo -h -N -o '%T' 2>/dev/null | head -n 1 || true; }
munge_works() { timeout 10 munge -n 2>/dev/null | timeout 10 unmunge >/dev/null 2>&1; }

for cmd in munged mungekey munge unmunge slurmctld slurmd sinfo sbatch scontrol; do
    command -v "$cmd" >/dev/null 2>&1 || PATH=$PATH:/usr/sbin:/sbin
    command -v "$cmd" >/dev/null 2>&1 || fail "$cmd not found (run scripts/setup.sh)"
done
[ "$(id -u)" -eq 0 ] || fail "must run as root (slurmd and munged need it)"

# Already up?
ctld=$(recorded slurmctld || true)
slurmd_pid=$(recorded slurmd || true)
if alive "$ctld" slurmctld && alive "$slurmd_pid" slurmd && munge_works; then
    case "$(node_state)" in
    idle* | mixed* | allocated* | completing*)
        say "already up (slurmctld $ctld, slurmd $slurmd_pid) in $DIR"
        print_env
        exit 0
        ;;
    esac
fi
# Half up: stop what is left of ours before starting afresh.
for name in slurmd slurmctld; do
    pid=$(recorded "$name" || true)
    if alive "$pid" "$name"; then
        say "stopping the $name ($pid) left from an earlier start"
        kill -TERM "$pid" 2>/dev/null || true
        for _ in $(seq 50); do alive "$pid" "$name" || break; sleep 0.2; done
        alive "$pid" "$name" && kill -KILL "$pid" 2>/dev/null || true
    fi
done

# munge
if munge_works; then
    say "munged already answers; using it"
else
    install -d -o munge -g munge -m 0755 /run/munge
    install -d -o munge -g munge -m 0700 /var/log/munge /etc/munge
    install -d -o munge -g munge -m 0711 /var/lib/munge
    if [ ! -s /etc/munge/munge.key ]; then
        say "creating /etc/munge/munge.key"
        mungekey --create --keyfile=/etc/munge/munge.key
    fi
    chown munge:munge /etc/munge/munge.key
    chmod 0600 /etc/munge/munge.key
    # A stale socket or pid file of a dead munged makes the new one refuse to start.
    old=$(cat /run/munge/munged.pid 2>/dev/null || true)
    if ! alive "$old" munged; then rm -f /run/munge/munged.pid /run/munge/munge.socket.2 /run/munge/munge.socket.2.lock; fi
    runuser -u munge -- munged --force || fail "munged did not start"
    for _ in $(seq 50); do munge_works && break; sleep 0.2; done
    munge_works || fail "munged started but munge -n | unmunge fails"
    record munged "$(cat /run/munge/munged.pid)"
    say "munged $(recorded munged) started"
fi

# slurm.conf
mkdir -p "$DIR/state/ctld" "$DIR/state/d" "$DIR/log" "$DIR/run"
node_line=$(slurmd -C | head -n 1)
case "$node_line" in NodeName=*) ;; *) fail "slurmd -C printed no node line: $node_line" ;; esac
node=${node_line%% *}
node=${node#NodeName=}
cat >"$CONF.tmp" <<EOF
# Written by scripts/slurm_up.sh: a single-node cluster for wetsweep's tests and studies.
ClusterName=wetsweep
SlurmctldHost=$node(127.0.0.1)
SlurmctldPort=$PORT
SlurmdPort=$((PORT + 1))
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
StateSaveLocation=$DIR/state/ctld
SlurmdSpoolDir=$DIR/state/d
SlurmctldPidFile=$DIR/run/slurmctld.pid
SlurmdPidFile=$DIR/run/slurmd.pid
SlurmctldLogFile=$DIR/log/slurmctld.log
SlurmdLogFile=$DIR/log/slurmd.log
SlurmctldDebug=info
SlurmdDebug=info
# No cgroups and no systemd here.
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SwitchType=switch/none
# One core a job, so that as many jobs run at once as the node has cores.
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
# Schedule a submitted job at once (about a second from sbatch to running).
SchedulerParameters=batch_sched_delay=0,sched_min_interval=0
# No database: finished jobs go to a text file; sacct has nothing to say.
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/filetxt
JobCompLoc=$DIR/log/jobcomp.txt
MaxArraySize=1001
MaxJobCount=20000
MinJobAge=300
KillWait=10
MailProg=/bin/true
InactiveLimit=0
SlurmctldTimeout=60
SlurmdTimeout=300
ReturnToService=2
$node_line NodeAddr=127.0.0.1 State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
EOF
mv "$CONF.tmp" "$CONF"

# Daemons: each forks into the background and writes its pid file.
rm -f "$DIR/run/slurmctld.pid" "$DIR/run/slurmd.pid"
wait_pidfile() {  # wait_pidfile FILE NAME
    local pid
    for _ in $(seq 100); do
        pid=$(cat "$1" 2>/dev/null || true)
        if alive "$pid" "$2"; then echo "$pid"; return 0; fi
        sleep 0.1
    done
    return 1
}
slurmctld -f "$CONF" || fail "slurmctld did not start"
ctld=$(wait_pidfile "$DIR/run/slurmctld.pid" slurmctld) || fail "slurmctld wrote no pid file or died"
record slurmctld "$ctld"
slurmd -f "$CONF" || fail "slurmd did not start"
slurmd_pid=$(wait_pidfile "$DIR/run/slurmd.pid" slurmd) || fail "slurmd wrote no pid file or died"
record slurmd "$slurmd_pid"
say "slurmctld $ctld, slurmd $slurmd_pid started; waiting for node $node"

deadline=$(($(date +%s) + TIMEOUT))
state=
while :; do
    alive "$ctld" slurmctld || fail "slurmctld died"
    alive "$slurmd_pid" slurmd || fail "slurmd died"
    state=$(node_state)
    case "$state" in
    idle*) break ;;
    down* | drain* | fail*)
        timeout 10 scontrol update nodename="$node" state=resume >/dev/null 2>&1 || true ;;
    esac
    [ "$(date +%s)" -lt "$deadline" ] || fail "node $node not idle after ${TIMEOUT} s (state '${state}')"
    sleep 0.5
done
say "node $node idle after $(elapsed) s; running a trivial batch job"

# A trivial batch job, followed with squeue (sbatch --wait would add seconds of its own polling).
rm -f "$DIR/log/up-check.out"
out=$(cd "$DIR" && timeout 30 sbatch --parsable --job-name=wetsweep-slurm-up \
    --output="$DIR/log/up-check.out" --time=1 --wrap='echo ok' 2>&1) || fail "sbatch failed: $out"
job=${out%%;*}
while :; do
    state=$(timeout 10 squeue -h -t all -j "$job" -o '%T' 2>/dev/null || true)
    case "$state" in
    COMPLETED)
        grep -qx ok "$DIR/log/up-check.out" 2>/dev/null && break
        fail "the trivial batch job $job completed without its output" ;;
    FAILED | CANCELLED* | TIMEOUT | NODE_FAIL | BOOT_FAIL | OUT_OF_MEMORY | DEADLINE | PREEMPTED)
        fail "the trivial batch job $job ended $state" ;;
    esac
    [ "$(date +%s)" -lt "$deadline" ] || fail "the trivial batch job $job not done after ${TIMEOUT} s (state '${state}')"
    sleep 0.2
done
say "up in $(elapsed) s (trivial job $job ran); config $CONF"
print_env
