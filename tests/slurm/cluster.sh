#!/usr/bin/env bash
# A single-node SLURM cluster on this machine for the SLURM executor test.
#   cluster.sh up    install slurm-wlm + munge if needed, write slurm.conf, start munged, slurmctld, slurmd
#   cluster.sh down  stop the daemons this script started (PIDs in $STATE), restore /etc/slurm/slurm.conf
# Needs root (CI and the developer machines run as root). No systemd: daemons are started by hand.
set -euo pipefail
STATE=${SLURM_TEST_STATE:-/tmp/stereo-uq-slurm}
cmd=${1:-}

up() {
  mkdir -p "$STATE"
  if ! command -v slurmctld >/dev/null 2>&1 || ! command -v munged >/dev/null 2>&1; then
    apt-get -o DPkg::Lock::Timeout=300 update -qq
    DEBIAN_FRONTEND=noninteractive apt-get install -y -qq -o DPkg::Lock::Timeout=300 --no-install-recommends \
      slurm-wlm munge >/dev/null
  fi
  host=$(hostname -s)
  getent hosts "$host" >/dev/null || echo "127.0.0.1 $host" >> /etc/hosts
  # munge: key, runtime dirs, daemon as the munge user
  mkdir -p /etc/munge /run/munge /var/lib/munge /var/log/munge
  if [ ! -s /etc/munge/munge.key ]; then
    dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key status=none
  fi
  chown -R munge:munge /etc/munge /run/munge /var/lib/munge /var/log/munge
  chmod 0700 /etc/munge /var/lib/munge /var/log/munge
  chmod 0400 /etc/munge/munge.key
  chmod 0755 /run/munge
  if ! pgrep -x munged >/dev/null; then
    runuser -u munge -- /usr/sbin/munged
    pgrep -x munged > "$STATE/munged.pid"
  fi
  # slurm.conf for this host: its CPUs and memory as slurmd itself reports them
  mkdir -p /etc/slurm /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
  node=$(slurmd -C | head -1 | sed 's/ UpTime=.*//')
  mem=$(echo "$node" | sed -n 's/.*RealMemory=\([0-9]*\).*/\1/p')
  node=$(echo "$node" | sed "s/RealMemory=[0-9]*/RealMemory=$((mem * 9 / 10))/")
  # keep a slurm.conf that is not ours, to put back on down
  if [ -f /etc/slurm/slurm.conf ] && [ ! -f "$STATE/slurm.conf.ours" ]; then
    cp /etc/slurm/slurm.conf "$STATE/slurm.conf.orig"
  fi
  touch "$STATE/slurm.conf.ours"
  cat > /etc/slurm/slurm.conf <<CONF
ClusterName=stereouq
SlurmctldHost=$host
SlurmUser=root
MpiDefault=none
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
ReturnToService=2
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmdSpoolDir=/var/spool/slurmd
StateSaveLocation=/var/spool/slurmctld
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_Core_Memory
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
SlurmctldTimeout=30
SlurmdTimeout=30
$node State=UNKNOWN
PartitionName=debug Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
  pgrep -x slurmctld >/dev/null || { slurmctld -c; sleep 1; pgrep -x slurmctld > "$STATE/slurmctld.pid"; }
  pgrep -x slurmd >/dev/null || { slurmd; sleep 1; pgrep -x slurmd > "$STATE/slurmd.pid"; }
  for _ in $(seq 60); do
    state=$(sinfo -h -n "$host" -o %T 2>/dev/null || true)
    case "$state" in
      idle*|mix*|alloc*) echo "slurm up: $host $state"; return 0 ;;
      down*|drain*) scontrol update nodename="$host" state=resume 2>/dev/null || true ;;
    esac
    sleep 1
  done
  echo "slurm did not come up; sinfo says: $(sinfo 2>&1)" >&2
  tail -20 /var/log/slurm/slurmctld.log /var/log/slurm/slurmd.log >&2 || true
  return 1
}

down() {
  scancel --user="$(id -un)" 2>/dev/null || true
  for d in slurmd slurmctld munged; do
    if [ -f "$STATE/$d.pid" ]; then
      mapfile -t pids < "$STATE/$d.pid"  # one per line: a daemon may have forked
      kill "${pids[@]}" 2>/dev/null || true
      for _ in $(seq 20); do kill -0 "${pids[@]}" 2>/dev/null || break; sleep 0.5; done
      rm -f "$STATE/$d.pid"
    fi
  done
  # without a controller, a leftover slurm.conf makes every SLURM client call (the Snakemake
  # SLURM plugin runs scontrol at import) wait ~10 s for it: put back what was there before
  if [ -f "$STATE/slurm.conf.ours" ]; then
    if [ -f "$STATE/slurm.conf.orig" ]; then
      mv "$STATE/slurm.conf.orig" /etc/slurm/slurm.conf
    else
      rm -f /etc/slurm/slurm.conf
    fi
    rm -f "$STATE/slurm.conf.ours"
  fi
}

case "$cmd" in
  up) up ;;
  down) down ;;
  *) echo "usage: $0 up|down" >&2; exit 2 ;;
esac
