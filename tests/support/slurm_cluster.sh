#!/usr/bin/env bash
# A private single-node Slurm cluster for the tests (Debian slurm-wlm and munge; must run as
# root, as slurmd does). Every file, port and pid is under DIR, so it does not touch a real
# cluster's configuration.
#   slurm_cluster.sh start DIR    writes DIR/slurm.conf, starts munged (if needed), slurmctld, slurmd
#   slurm_cluster.sh stop DIR     stops what start started
# With SLURM_CONF=DIR/slurm.conf, sbatch, squeue and sinfo talk to it.
set -euo pipefail
cmd=${1:?start or stop}
dir=$(cd "${2:?DIR}" && pwd)
case $cmd in
  start)
    for p in slurmctld slurmd sbatch munged; do command -v "$p" >/dev/null || { echo "slurm_cluster: $p not found (apt-get install slurm-wlm)" >&2; exit 2; }; done
    mkdir -p "$dir/state" "$dir/spool"
    host=$(hostname -s)
    port=$((20000 + ($$ % 10000) * 2))
    cores=$(nproc)
    cat > "$dir/slurm.conf" <<CONF
ClusterName=arthrotest
SlurmctldHost=$host
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$dir/state
SlurmdSpoolDir=$dir/spool
SlurmctldPidFile=$dir/slurmctld.pid
SlurmdPidFile=$dir/slurmd.pid
SlurmctldPort=$port
SlurmdPort=$((port + 1))
SlurmctldLogFile=$dir/slurmctld.log
SlurmdLogFile=$dir/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
NodeName=$host CPUs=$cores State=UNKNOWN
PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP
CONF
    if ! pgrep -x munged >/dev/null; then
      [[ -f /etc/munge/munge.key ]] || { echo "slurm_cluster: /etc/munge/munge.key missing (the munge package makes it)" >&2; exit 2; }
      mkdir -p /run/munge && chown munge:munge /run/munge
      runuser -u munge -- munged
      touch "$dir/started_munged"
    fi
    export SLURM_CONF=$dir/slurm.conf
    slurmctld
    slurmd
    for _ in $(seq 60); do
      if sinfo -h -o %t 2>/dev/null | grep -q idle; then exit 0; fi
      sleep 0.5
    done
    echo "slurm_cluster: the node did not come up; logs in $dir" >&2
    tail -n 20 "$dir/slurmctld.log" "$dir/slurmd.log" >&2 || true
    exit 1
    ;;
  stop)
    for d in slurmd slurmctld; do
      if [[ -f $dir/$d.pid ]]; then kill "$(cat "$dir/$d.pid")" 2>/dev/null || true; fi
    done
    if [[ -f $dir/started_munged ]]; then pkill -x munged || true; fi
    ;;
  *) echo "usage: slurm_cluster.sh start|stop DIR" >&2; exit 2 ;;
esac
