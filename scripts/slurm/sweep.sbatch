#!/usr/bin/env bash
# One shard of a polypack sweep per Slurm array task; a dependent job merges them.
#
#   sbatch --array=1-4 scripts/slurm/sweep.sbatch OUT [host sweep flags ...]
#   # when all tasks are done (or: sbatch --dependency=afterok:<jobid> --wrap "host merge ..."):
#   host merge --out OUT OUT/shard-*
#
# Task i of N runs `host sweep FLAGS --shard i/N --out OUT/shard-i` on its CPUs. Shards are
# resumable like any sweep: a requeued or resubmitted task continues from its checkpoints.
# The host binary: $POLYPACK_HOST, else `host` on PATH.
#SBATCH --job-name=polypack
#SBATCH --cpus-per-task=2
#SBATCH --output=polypack-%A_%a.log
set -euo pipefail
out=${1:?usage: sbatch --array=1-N sweep.sbatch OUT [host sweep flags]}
shift
host=${POLYPACK_HOST:-host}
i=${SLURM_ARRAY_TASK_ID:?run as an array job: sbatch --array=1-N}
n=${SLURM_ARRAY_TASK_COUNT:?run as an array job}
first=${SLURM_ARRAY_TASK_MIN:-1}
shard=$((i - first + 1))
exec "$host" sweep "$@" --shard "$shard/$n" --threads "${SLURM_CPUS_PER_TASK:-1}" \
  --out "$out/shard-$shard"
