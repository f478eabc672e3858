#!/usr/bin/env bash
# End-to-end check of the Slurm path on this machine: installs Slurm and munge from Debian,
# starts a one-node cluster on localhost, runs a small sharded sweep as a job array through
# sbatch, merges the shards and compares the result with a single-process sweep, bit for bit
# (every file but the wall times). Needs root. Usage: scripts/slurm/test-local.sh
set -euo pipefail
cd "$(dirname "$0")/../.."
if ! command -v slurmctld >/dev/null; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq slurm-wlm munge >/dev/null
fi
cargo build --release -q -p polypack-host --bin host
export POLYPACK_HOST=$PWD/target/release/host
work=$(mktemp -d /tmp/polypack-slurm.XXXXXX)
chmod 755 "$work"

# A one-node cluster: no cgroups, no accounting, everything under $work.
cpus=$(nproc)
mkdir -p /etc/slurm "$work/spool/ctld" "$work/spool/d" /run/munge
cat > /etc/slurm/slurm.conf <<CONF
ClusterName=polypack-test
SlurmctldHost=localhost
SlurmUser=root
SlurmdUser=root
AuthType=auth/munge
StateSaveLocation=$work/spool/ctld
SlurmdSpoolDir=$work/spool/d
SlurmctldPidFile=$work/slurmctld.pid
SlurmdPidFile=$work/slurmd.pid
SlurmctldLogFile=$work/slurmctld.log
SlurmdLogFile=$work/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
JobAcctGatherType=jobacct_gather/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
ReturnToService=2
MpiDefault=none
NodeName=localhost CPUs=$cpus State=UNKNOWN
PartitionName=test Nodes=localhost Default=YES MaxTime=INFINITE State=UP
CONF
echo "CgroupPlugin=autodetect" > /etc/slurm/cgroup.conf
if [ ! -s /etc/munge/munge.key ]; then
  mkdir -p /etc/munge
  dd if=/dev/urandom bs=1 count=1024 of=/etc/munge/munge.key 2>/dev/null
fi
chown -R munge: /etc/munge /run/munge 2>/dev/null || true
chmod 400 /etc/munge/munge.key
pgrep -x munged >/dev/null || sudo -u munge munged 2>/dev/null || munged --force
cleanup() {
  scancel --quiet --user=root 2>/dev/null || true
  scontrol shutdown 2>/dev/null || true
  sleep 1
  [ -f "$work/slurmd.pid" ] && kill "$(cat "$work/slurmd.pid")" 2>/dev/null || true
  [ -f "$work/slurmctld.pid" ] && kill "$(cat "$work/slurmctld.pid")" 2>/dev/null || true
}
trap cleanup EXIT
slurmctld -i
slurmd
for _ in $(seq 60); do
  sinfo -h -o %T 2>/dev/null | grep -qE '^(idle|mixed)' && break
  sleep 1
done
sinfo

flags=(--alpha 1,2 --seeds 1,2 --particles 150 --force --quiet --net-tol 0.02)
echo "== single-process sweep"
"$POLYPACK_HOST" sweep "${flags[@]}" --out "$work/single" >/dev/null
echo "== job array of 2 shards through sbatch"
job=$(sbatch --parsable --wait --array=1-2 --cpus-per-task=1 --chdir="$work" \
  scripts/slurm/sweep.sbatch "$work/sharded" "${flags[@]}")
echo "job $job finished"
"$POLYPACK_HOST" merge --quiet --out "$work/merged" "$work/sharded"/shard-* >/dev/null

echo "== compare"
strip_wall() { # summary.csv without the wall_time_s column
  awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "wall_time_s") c = i }
           { out = ""; for (i = 1; i <= NF; i++) if (i != c) out = out (out == "" ? "" : ",") $i; print out }' "$1"
}
diff <(strip_wall "$work/single/summary.csv") <(strip_wall "$work/merged/summary.csv")
# The statistics over seeds and the comparison with the paper, but for the wall time's.
diff <(grep -v ',wall_time_s,' "$work/single/summary_stats.csv") \
  <(grep -v ',wall_time_s,' "$work/merged/summary_stats.csv")
diff <(grep -v '^| wall time' "$work/single/paper_comparison.md") \
  <(grep -v '^| wall time' "$work/merged/paper_comparison.md")
status=0
(cd "$work/single" && find . -type f ! -name 'wall_time.txt' ! -name 'result.csv' ! -name 'summary.csv' ! -name 'summary_stats.csv' ! -name 'paper_comparison.md' ! -path './figures/*' | sort) > "$work/files"
while read -r f; do
  cmp -s "$work/single/$f" "$work/merged/$f" || { echo "differs: $f"; status=1; }
done < "$work/files"
echo "$(wc -l < "$work/files") files compared; state hashes:"
awk -F, 'NR == 1 { for (i = 1; i <= NF; i++) if ($i == "state_hash") h = i } { print $1 "," $3 "," $h }' \
  "$work/merged/summary.csv"
[ $status = 0 ] && echo "OK: the Slurm-sharded sweep equals the single-process sweep bit for bit"
exit $status
