#!/usr/bin/env bash
# One shard of a dataset as a Slurm job-array task: the array's tasks split the grid between
# them (ecotraj dataset --shard slurm: shard SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN of
# SLURM_ARRAY_TASK_COUNT) and each leaves its trajectories in $OUT.shards/<task id>/.partial;
# dataset_merge.sbatch then writes the dataset. A shard that is cut short resumes when its
# array task is run again. See experiments/cluster/README.md.
#
#   jid=$(sbatch --parsable --array=0-15 experiments/cluster/dataset_array.sbatch)
#   sbatch --dependency=afterok:$jid experiments/cluster/dataset_merge.sbatch
#
# Settings (environment, exported to the job by sbatch): ROBOT (default ur5e), CONFIG (a
# dataset config; default: the robot's shipped one), OUT (default out/$ROBOT/dataset), SETS
# (default grid,inside,outside), ECOTRAJ (the command; default ecotraj on PATH).
#SBATCH --job-name=ecotraj-dataset
#SBATCH --cpus-per-task=4
#SBATCH --time=02:00:00
#SBATCH --output=ecotraj-dataset-%A_%a.log
set -euo pipefail
: "${SLURM_ARRAY_TASK_ID:?run as a Slurm job array (sbatch --array=0-N)}"
ROBOT=${ROBOT:-ur5e}
OUT=${OUT:-out/$ROBOT/dataset}
SETS=${SETS:-grid,inside,outside}
ECOTRAJ=${ECOTRAJ:-ecotraj}
THREADS=${SLURM_CPUS_PER_TASK:-1}
config=()
if [ -n "${CONFIG:-}" ]; then config=(--config "$CONFIG"); fi

mkdir -p "$OUT.shards"
exec "$ECOTRAJ" dataset --robot "$ROBOT" "${config[@]}" --sets "$SETS" --shard slurm \
  --threads "$THREADS" --out "$OUT.shards/$SLURM_ARRAY_TASK_ID"
