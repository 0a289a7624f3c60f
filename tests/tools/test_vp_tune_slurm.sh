#!/usr/bin/env bash
# vp-tune on a real Slurm: a private single-node cluster (slurmctld + slurmd from Debian's
# slurm-wlm on 127.0.0.1, its own slurm.conf, state and ports in a temp dir, auth/none since
# nothing leaves the machine) runs the job-array script that vp-tune --sbatch writes; the shards'
# results, merged, are byte-identical to the single run.
# Skips (exit 77) when slurm-wlm is not installed or the test does not run as root (slurmd
# must, to start job steps as the submitting user).
# usage: test_vp_tune_slurm.sh BIN_DIR
set -euo pipefail
BIN=$(cd "$1" && pwd)
. "$(dirname "$0")/../lib.sh"
T="$BIN/vp-tune"
SET=$(cd "$(dirname "$0")" && pwd)/tune_set.ini
for p in slurmctld slurmd sbatch sinfo scontrol; do
  command -v $p >/dev/null || { echo "SKIP: $p not installed (Debian package slurm-wlm)"; exit 77; }
done
[ "$(id -u)" -eq 0 ] || { echo "SKIP: a private slurmd needs root"; exit 77; }
W=$(mktemp -d "${TMPDIR:-/tmp}/vp-tune-slurm.XXXXXX")
export SLURM_CONF="$W/slurm.conf"
cleanup() {
  for f in "$W/slurmctld.pid" "$W/slurmd.pid"; do
    [ -s "$f" ] && kill "$(cat "$f")" 2>/dev/null || true
  done
  sleep 0.5
  rm -rf "$W"
}
trap cleanup EXIT
cd "$W"
mkdir -p state spool
# two free TCP ports for the daemons (a busy one fails the start with "Address already in use")
port_free() { ! (exec 3<>"/dev/tcp/127.0.0.1/$1") 2>/dev/null; }
base=$((20000 + $$ % 20000))
while ! port_free $base || ! port_free $((base + 1)); do base=$((base + 2)); done
cat >slurm.conf <<EOF
ClusterName=vptest
SlurmctldHost=$(hostname -s)(127.0.0.1)
SlurmctldPort=$base
SlurmdPort=$((base + 1))
AuthType=auth/none
CredType=cred/none
SlurmUser=root
SlurmdUser=root
StateSaveLocation=$W/state
SlurmdSpoolDir=$W/spool
SlurmctldPidFile=$W/slurmctld.pid
SlurmdPidFile=$W/slurmd.pid
SlurmctldLogFile=$W/slurmctld.log
SlurmdLogFile=$W/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/builtin
ReturnToService=2
MpiDefault=none
MailProg=/bin/true
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=vpnode0 NodeHostname=$(hostname) NodeAddr=127.0.0.1 CPUs=$(nproc) State=UNKNOWN
PartitionName=vp Nodes=vpnode0 Default=YES MaxTime=INFINITE State=UP
EOF
slurmctld -c || fail "slurmctld did not start: $(tail -n 5 slurmctld.log 2>/dev/null)"
slurmd -N vpnode0 || fail "slurmd did not start: $(tail -n 5 slurmd.log 2>/dev/null)"
up=0
for _ in $(seq 1 100); do
  if timeout 5 sinfo -h -N -o '%N %t' 2>/dev/null | grep -Eq '^vpnode0 (idle|mix|alloc)'; then up=1; break; fi
  sleep 0.2
done
[ $up -eq 1 ] || fail "node not idle after 20 s: $(sinfo -N 2>&1 | tail -n 2); $(tail -n 3 slurmd.log)"
echo "ok: private Slurm up: $(sinfo -h -o '%P %a %D %t %C')"

cp "$SET" set.ini
"$T" -q -j 2 -o one.csv -s one.json set.ini
"$T" --sbatch job.sbatch --shard-count 3 set.ini
# --wait: sbatch returns when every array task has ended, with the array's exit status
sbatch --wait -o 'task-%a.out' job.sbatch >sbatch.out 2>&1 \
  || fail "sbatch --wait: $(cat sbatch.out); $(cat task-*.out 2>/dev/null | tail -n 5)"
job=$(sed -n 's/^Submitted batch job \([0-9]*\)$/\1/p' sbatch.out)
[ -n "$job" ] || fail "no job id from sbatch: $(cat sbatch.out)"
n=$(ls shard-*.csv 2>/dev/null | wc -l)
[ "$n" -eq 3 ] || fail "$n shard results of 3 (job $job): $(ls)"
"$T" -q --merge -o sm.csv -s sm.json set.ini shard-0.csv shard-1.csv shard-2.csv
cmp one.csv sm.csv && cmp one.json sm.json || fail "Slurm shards differ from the single run"
echo "ok: Slurm job $job, array of 3 tasks on slurmd: merged = single run, byte for byte"
