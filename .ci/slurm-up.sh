#!/bin/bash
# Starts a single-node SLURM cluster on this machine for tests/slurm.rs:
# munged (as user munge), slurmctld and slurmd with a minimal configuration
# in $DISCFLOW_SLURM_DIR (default /tmp/discflow-slurm). Prints the line to
# export SLURM_CONF. Stop it with .ci/slurm-down.sh.
#
#   source <(.ci/slurm-up.sh)     # or: eval "$(.ci/slurm-up.sh)"
set -euo pipefail
dir=${DISCFLOW_SLURM_DIR:-/tmp/discflow-slurm}
if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
    if [ "$(id -u)" = 0 ] && command -v apt-get >/dev/null; then
        echo "installing slurm-wlm and munge" >&2
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >&2 \
            || { apt-get update -qq >&2 && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >&2; }
    else
        echo "slurm-up: slurmctld/munged not installed (apt-get install slurm-wlm munge)" >&2
        exit 1
    fi
fi
host=$(hostname -s)
cpus=$(nproc)
mkdir -p "$dir"/{state,spool,log}

# munge: a key, the daemon as user munge
if [ ! -s /etc/munge/munge.key ]; then
    mungekey -c -f -k /etc/munge/munge.key >&2 || dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
fi
chown munge:munge /etc/munge/munge.key && chmod 400 /etc/munge/munge.key
mkdir -p /run/munge /var/log/munge /var/lib/munge && chown munge:munge /run/munge /var/log/munge /var/lib/munge
if ! pgrep -x munged >/dev/null; then
    su -s /bin/sh munge -c "munged --force" </dev/null >/dev/null 2>&1 \
        || runuser -u munge -- munged --force </dev/null >/dev/null 2>&1
fi

cat > "$dir/slurm.conf" <<CONF
ClusterName=discflow
SlurmctldHost=$host
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SlurmUser=root
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldLogFile=$dir/log/slurmctld.log
SlurmdLogFile=$dir/log/slurmd.log
SlurmctldPort=6817
SlurmdPort=6818
MinJobAge=3600
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF="$dir/slurm.conf"
# daemons get no inherited descriptors: a caller reading our output must not wait for them
pgrep -x slurmctld >/dev/null || slurmctld -c </dev/null >/dev/null 2>&1
pgrep -x slurmd >/dev/null || slurmd </dev/null >/dev/null 2>&1
for _ in $(seq 60); do
    if sinfo -h -o %t 2>/dev/null | grep -qE '^(idle|mix|alloc)'; then
        echo "export SLURM_CONF=$SLURM_CONF"
        exit 0
    fi
    sleep 1
done
echo "slurm-up: the node did not come up; see $dir/log/" >&2
sinfo >&2 || true
exit 1
