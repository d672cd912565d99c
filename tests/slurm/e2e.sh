#!/usr/bin/env bash
# End-to-end test on a real one-node Slurm cluster: installs slurm-wlm and munge from Debian's
# packages if missing, starts munged, slurmctld and slurmd with a minimal configuration (its
# own ports and state folder, /etc/slurm untouched), submits `safezones sbatch
# experiments/smoke.toml --shards 3 --submit`, waits for the merge job and compares the merged
# runs.csv byte for byte with a single-machine run; then the same for a two-point sweep as 2
# array tasks (sweep.csv and every point's runs.csv). Stops the daemons by their pid files.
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

# Submits EXPERIMENT as SHARDS array tasks into OUT and waits for the array and the merge job.
submit_and_wait() {
  local answer array merge
  answer=$("$bin" sbatch "$1" --shards "$2" --cpus-per-task 1 --time 00:15:00 --out "$3" --submit)
  echo "slurm e2e: $answer"
  array=$(echo "$answer" | sed -n 's/.*array job \([0-9]*\).*/\1/p')
  merge=$(echo "$answer" | sed -n 's/.*merge job \([0-9]*\).*/\1/p')
  for _ in $(seq 900); do
    [ -z "$(squeue -h -j "$array,$merge" 2>/dev/null)" ] && break
    sleep 1
  done
}

start=$(date +%s)
cd "$root"
submit_and_wait experiments/smoke.toml 3 "$work/cluster"
[ -s "$work/cluster/runs.csv" ] || { echo "slurm e2e: no merged runs.csv"; tail -n 20 "$work/cluster/slurm/"*.log "$work/log/"*; exit 1; }
"$bin" run experiments/smoke.toml --out "$work/single" >/dev/null 2>&1
passed=0
failed=0
if cmp "$work/cluster/runs.csv" "$work/single/runs.csv"; then
  echo "slurm e2e: merged runs.csv of 3 array tasks is byte-identical to a single-machine run ($(( $(date +%s) - start )) s)"
  passed=$((passed + 1))
else
  failed=$((failed + 1))
fi

# A sweep (two points, two simulations) as 2 array tasks: the merged sweep.csv and every
# point's runs.csv equal a single-machine run of the sweep.
start=$(date +%s)
sed -e "s#\"\.\./#\"$root/#" -e 's/^simulations = 4/simulations = 2/' experiments/smoke.toml > "$work/sweep.toml"
printf '\n[[sweep.axis]]\nkey = "approach.2.candidates"\nvalues = [5, 10]\n' >> "$work/sweep.toml"
submit_and_wait "$work/sweep.toml" 2 "$work/sweep-cluster"
[ -s "$work/sweep-cluster/sweep.csv" ] || { echo "slurm e2e: no merged sweep.csv"; tail -n 20 "$work/sweep-cluster/slurm/"*.log "$work/log/"*; exit 1; }
"$bin" run "$work/sweep.toml" --out "$work/sweep-single" >/dev/null 2>&1
if cmp "$work/sweep-cluster/sweep.csv" "$work/sweep-single/sweep.csv" \
  && cmp "$work/sweep-cluster/points/0/runs.csv" "$work/sweep-single/points/0/runs.csv" \
  && cmp "$work/sweep-cluster/points/1/runs.csv" "$work/sweep-single/points/1/runs.csv"; then
  echo "slurm e2e: merged sweep of 2 array tasks is byte-identical to a single-machine run ($(( $(date +%s) - start )) s)"
  passed=$((passed + 1))
else
  failed=$((failed + 1))
fi
echo "slurm-e2e: $passed passed, $failed failed"
[ "$failed" -eq 0 ]
