#!/usr/bin/env bash
# A one-node Slurm cluster on this machine, for the scale-out test (CI) and for trying
# `cullbench run --engine slurm` / `history run --engine slurm` without a cluster.
#   scripts/slurm-local.sh start    configure munge and Slurm (slurm-wlm, munge from Debian),
#                                   start munged, slurmctld and slurmd; wait until the node is idle
#   scripts/slurm-local.sh stop     stop the daemons
# Needs root (it writes /etc/slurm and /etc/munge). No cgroups needed: processes are tracked with
# proctrack/linuxproc, and accounting is off.
set -euo pipefail
cmd="${1:-start}"
conf=/etc/slurm/slurm.conf
node="$(hostname -s)"
case "$cmd" in
stop)
    pkill -x slurmd || true; pkill -x slurmctld || true; pkill -x munged || true
    exit 0 ;;
start) ;;
*) echo "usage: slurm-local.sh start|stop" >&2; exit 2 ;;
esac
for t in munged slurmctld slurmd sbatch sinfo; do
    command -v "$t" >/dev/null || { echo "slurm-local: $t missing (apt-get install -y slurm-wlm munge)" >&2; exit 2; }
done
mkdir -p /etc/munge /var/lib/munge /var/log/munge /run/munge /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom of=/etc/munge/munge.key bs=1024 count=1 status=none
fi
chown -R munge:munge /etc/munge /var/lib/munge /var/log/munge /run/munge 2>/dev/null || true
chmod 700 /etc/munge; chmod 400 /etc/munge/munge.key
pgrep -x munged >/dev/null || runuser -u munge -- /usr/sbin/munged
cpus="$(nproc)"
# The node as slurmd sees it (sockets, cores, memory), so slurmd accepts its own line.
nodeline="$(slurmd -C | head -1)"
cat > "$conf" <<CONF
# Written by scripts/slurm-local.sh: one node, this machine.
ClusterName=cullbench
SlurmctldHost=$node
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
MpiDefault=none
ReturnToService=2
SchedulerType=sched/backfill
$nodeline State=UNKNOWN
PartitionName=debug Nodes=$node Default=YES MaxTime=INFINITE State=UP
CONF
pkill -x slurmd || true; pkill -x slurmctld || true; sleep 1
slurmctld
slurmd
for _ in $(seq 60); do
    if sinfo -h -o '%T' 2>/dev/null | grep -qE '^(idle|mixed)'; then
        echo "slurm-local: node $node up ($cpus CPUs)"; exit 0
    fi
    scontrol update nodename="$node" state=resume >/dev/null 2>&1 || true
    sleep 1
done
echo "slurm-local: the node did not come up; see /var/log/slurm/" >&2
sinfo >&2 || true; tail -20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
exit 1
