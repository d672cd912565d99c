#!/usr/bin/env bash
# End-to-end test on a real one-node Slurm cluster: installs slurm-wlm and munge from Debian's
# packages if missing, starts munged, slurmctld and slurmd with a minimal configuration (its
# own ports and state folder, /etc/slurm untouched), submits `safezones sbatch
# experiments/smoke.toml --shards 3 --submit`, waits for the merge job and compares the merged
# runs.csv byte for byte with a single-machine run. Stops the daemons by their pid files.
# Needs root (as CI runs) and target/release/safezones (built by `cargo test --release`).
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=$root/target/release/safezones
[ -x "$bin" ] || { echo "slurm e2e: $bin missing; run cargo test --release first" >&2; exit 1; }
work=$(mktemp -d /tmp/safezones-slurm.XXXXXX)
started=()

cleanup() {
  for pidfile in "${started[@]}"; do
    [ -s "$pidfile" ] && kill "$(cat "$pidfile")" 2>/dev/null || true
  done
  sleep 1
  rm -rf "$work"
}
trap cleanup EXIT

if ! command -v slurmctld >/dev/null || ! command -v munged >/dev/null; then
  echo "slurm e2e: installing slurm-wlm and munge"
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends slurm-wlm munge >/dev/null
fi

mkdir -p /run/munge /var/log/munge /var/lib/munge
chown munge:munge /run/munge /var/log/munge /var/lib/munge
chmod 0755 /run/munge
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge && chown munge:munge /etc/munge && chmod 0700 /etc/munge
  runuser -u munge -- mungekey --create --keyfile=/etc/munge/munge.key
fi
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- /usr/sbin/munged --pid-file=/run/munge/safezones-test.pid
  started+=(/run/munge/safezones-test.pid)
  for _ in $(seq 50); do munge -n 2>/dev/null | unmunge >/dev/null 2>&1 && break; sleep 0.1; done
fi

host=$(hostname -s)
mem=$(( $(free -m | awk '/Mem/ {print $2}') - 1024 ))
mkdir -p "$work/state" "$work/spool" "$work/log"
cat > "$work/slurm.conf" <<CONF
ClusterName=safezones-test
SlurmctldHost=$host
AuthType=auth/munge
CredType=cred/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_Core
SchedulerType=sched/backfill
MpiDefault=none
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$work/state
SlurmdSpoolDir=$work/spool
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/log/slurmctld.log
SlurmdLogFile=$work/log/slurmd.log
SlurmctldPort=16917
SlurmdPort=16918
ReturnToService=2
JobCompType=jobcomp/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$(nproc) RealMemory=$mem State=UNKNOWN
PartitionName=test Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
export SLURM_CONF=$work/slurm.conf
slurmctld -c
started+=("$work/slurmctld.pid")
slurmd -c
started+=("$work/slurmd.pid")
for _ in $(seq 100); do sinfo -h -o %T 2>/dev/null | grep -q idle && break; sleep 0.2; done
sinfo -h -o %T | grep -q idle || { echo "slurm e2e: node not idle"; cat "$work/log/"*; exit 1; }

start=$(date +%s)
cd "$root"
answer=$("$bin" sbatch experiments/smoke.toml --shards 3 --cpus-per-task 1 --time 00:15:00 --out "$work/cluster" --submit)
echo "slurm e2e: $answer"
array=$(echo "$answer" | sed -n 's/.*array job \([0-9]*\).*/\1/p')
merge=$(echo "$answer" | sed -n 's/.*merge job \([0-9]*\).*/\1/p')
for _ in $(seq 900); do
  [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
  sleep 1
done
[ -s "$work/cluster/runs.csv" ] || { echo "slurm e2e: no merged runs.csv"; tail -n 20 "$work/cluster/slurm/"*.log "$work/log/"*; exit 1; }
"$bin" run experiments/smoke.toml --out "$work/single" >/dev/null 2>&1
if cmp "$work/cluster/runs.csv" "$work/single/runs.csv"; then
  echo "slurm e2e: merged runs.csv of 3 array tasks is byte-identical to a single-machine run ($(( $(date +%s) - start )) s)"
  echo "slurm-e2e: 1 passed, 0 failed"
else
  echo "slurm-e2e: 0 passed, 1 failed"
  exit 1
fi
