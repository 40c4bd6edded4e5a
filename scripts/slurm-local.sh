#!/usr/bin/env bash
# A single-node Slurm on this machine, for trying scripts/slurm-campaign.sh without a cluster.
#
#   scripts/slurm-local.sh           # install (if missing), configure, start; idempotent
#   scripts/slurm-local.sh status    # sinfo and the daemons' pids
#   scripts/slurm-local.sh stop      # stop slurmd, slurmctld and munged (by their pid files)
#
# Debian 12 packages (slurmctld, slurmd, slurm-client, munge), run as root, no systemd needed: the daemons are started
# directly. No cgroups (proctrack/linuxproc, task/none) and no accounting, so it works inside a
# container. One node named $(hostname) with all its CPUs in partition "debug". Each step prints
# how long it took.
#
# Environment: SLURM_LOCAL_CPUS (default: nproc), SLURM_LOCAL_CLUSTER (default: local).
set -euo pipefail

conf_dir=/etc/slurm
conf=$conf_dir/slurm.conf
spool=/var/spool/slurmctld
slurmd_spool=/var/spool/slurmd
log_dir=/var/log/slurm
run_dir=/run/slurm
ctld_pid=$run_dir/slurmctld.pid
slurmd_pid=$run_dir/slurmd.pid
munge_pid=/run/munge/munged.pid

host=$(hostname -s)
cpus=${SLURM_LOCAL_CPUS:-$(nproc)}
cluster=${SLURM_LOCAL_CLUSTER:-local}

die() { echo "slurm-local: $*" >&2; exit 1; }
now() { date +%s.%N; }
elapsed() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1f", b - a }'; }
alive() { [[ -f $1 ]] && kill -0 "$(cat "$1")" 2>/dev/null; }

[[ $(id -u) -eq 0 ]] || die "run as root (it installs packages and starts daemons)"

# Ends the daemon whose pid file is $1 and waits (up to 10 s) until it has gone.
stop_daemon() {
    local pid
    alive "$1" || return 0
    pid=$(cat "$1")
    kill "$pid"
    for _ in $(seq 100); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
    echo "stopped $(basename "$1" .pid) (pid $pid)"
}

stop() {
    local f
    for f in "$slurmd_pid" "$ctld_pid" "$munge_pid"; do stop_daemon "$f"; done
}

status() {
    local f
    for f in "$munge_pid" "$ctld_pid" "$slurmd_pid"; do
        if alive "$f"; then echo "$(basename "$f" .pid): running, pid $(cat "$f")"
        else echo "$(basename "$f" .pid): not running"; fi
    done
    sinfo 2>/dev/null || true
}

case "${1:-start}" in
    start) ;;
    stop) stop; exit 0 ;;
    status) status; exit 0 ;;
    *) echo "usage: $0 [start|status|stop]" >&2; exit 2 ;;
esac

t_all=$(now)

# 1. Packages.
t=$(now)
if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null; then
    echo "install: slurmctld, slurmd and munged already installed"
else
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -q >/dev/null
    # The daemons and the client commands only: the slurm-wlm metapackage adds some 40 plugin
    # and -dev packages that a single node does not use.
    apt-get install -y -q --no-install-recommends slurmctld slurmd slurm-client munge >/dev/null
    echo "install: slurmctld slurmd slurm-client munge installed in $(elapsed "$t") s"
fi

# 2. Configuration (rewritten only when it differs).
mkdir -p "$conf_dir" "$spool" "$slurmd_spool" "$log_dir" "$run_dir"
chown slurm:slurm "$spool" "$log_dir" "$run_dir"
new_conf=$(cat <<EOF
# Written by scripts/slurm-local.sh: a single-node cluster, no cgroups, no accounting.
ClusterName=$cluster
SlurmctldHost=$host
SlurmUser=slurm
SlurmdUser=root
AuthType=auth/munge
CredType=cred/munge
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
ReturnToService=2
StateSaveLocation=$spool
SlurmdSpoolDir=$slurmd_spool
SlurmctldPidFile=$ctld_pid
SlurmdPidFile=$slurmd_pid
SlurmctldLogFile=$log_dir/slurmctld.log
SlurmdLogFile=$log_dir/slurmd.log
SlurmctldTimeout=30
SlurmdTimeout=60
InactiveLimit=0
MinJobAge=300
KillWait=10
Waittime=0
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
EOF
)
if [[ -f $conf ]] && [[ "$(cat "$conf")" == "$new_conf" ]]; then
    echo "config: $conf unchanged"
    conf_changed=0
else
    printf '%s\n' "$new_conf" >"$conf"
    echo "config: wrote $conf ($host, $cpus CPUs, partition debug)"
    conf_changed=1
fi

# 3. munged.
t=$(now)
if alive "$munge_pid" && munge -n </dev/null | unmunge >/dev/null 2>&1; then
    echo "munged: already running (pid $(cat "$munge_pid"))"
else
    mkdir -p /run/munge /var/lib/munge /var/log/munge
    chown munge:munge /run/munge /var/lib/munge /var/log/munge
    chmod 0755 /run/munge
    if [[ ! -s /etc/munge/munge.key ]]; then
        dd if=/dev/urandom of=/etc/munge/munge.key bs=1 count=1024 status=none
        chown munge:munge /etc/munge/munge.key
        chmod 0400 /etc/munge/munge.key
    fi
    runuser -u munge -- /usr/sbin/munged
    for _ in $(seq 50); do
        munge -n </dev/null | unmunge >/dev/null 2>&1 && break
        sleep 0.1
    done
    munge -n </dev/null | unmunge >/dev/null 2>&1 || die "munged did not come up (see /var/log/munge/munged.log)"
    echo "munged: started in $(elapsed "$t") s"
fi

# 4. slurmctld, slurmd (restarted when the configuration changed).
if [[ $conf_changed -eq 1 ]]; then
    stop_daemon "$slurmd_pid"
    stop_daemon "$ctld_pid"
fi
t=$(now)
if alive "$ctld_pid"; then
    echo "slurmctld: already running (pid $(cat "$ctld_pid"))"
else
    /usr/sbin/slurmctld
    for _ in $(seq 100); do scontrol ping 2>/dev/null | grep -q UP && break; sleep 0.1; done
    scontrol ping 2>/dev/null | grep -q UP || die "slurmctld did not come up (see $log_dir/slurmctld.log)"
    echo "slurmctld: started in $(elapsed "$t") s"
fi
t=$(now)
if alive "$slurmd_pid"; then
    echo "slurmd: already running (pid $(cat "$slurmd_pid"))"
else
    /usr/sbin/slurmd
    echo "slurmd: started"
fi

# 5. Wait for the node to be usable (a node left DOWN/DRAIN by an earlier run is resumed).
for _ in $(seq 300); do
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null | head -n1)
    case "$state" in
        idle*|mixed*|allocated*|completing*) break ;;
        down*|drain*|fail*)
            scontrol update NodeName="$host" State=RESUME 2>/dev/null || true ;;
    esac
    sleep 0.1
done
case "$state" in
    idle*|mixed*|allocated*|completing*) ;;
    *) die "node $host is '$state' (see $log_dir/slurmd.log and $log_dir/slurmctld.log)" ;;
esac
echo "node $host: $state after $(elapsed "$t") s"
echo "slurm-local: ready in $(elapsed "$t_all") s"
sinfo
