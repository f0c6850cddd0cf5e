#!/usr/bin/env bash
# The dataset from the shards of dataset_array.sbatch (same settings: ROBOT, CONFIG, OUT, SETS,
# ECOTRAJ): merges every $OUT.shards/<id> into $OUT and writes samples.csv and meta.json,
# byte-identical to a single-process run; tasks a shard did not finish are solved here. The
# shard directories are left for the user to remove. See experiments/cluster/README.md.
#SBATCH --job-name=ecotraj-dataset-merge
#SBATCH --cpus-per-task=4
#SBATCH --time=01:00:00
#SBATCH --output=ecotraj-dataset-merge-%j.log
set -euo pipefail
ROBOT=${ROBOT:-ur5e}
OUT=${OUT:-out/$ROBOT/dataset}
SETS=${SETS:-grid,inside,outside}
ECOTRAJ=${ECOTRAJ:-ecotraj}
THREADS=${SLURM_CPUS_PER_TASK:-1}
config=()
if [ -n "${CONFIG:-}" ]; then config=(--config "$CONFIG"); fi

shards=$(find "$OUT.shards" -mindepth 1 -maxdepth 1 -type d | sort | paste -sd, -)
[ -n "$shards" ] || { echo "no shard directories in $OUT.shards" >&2; exit 2; }
exec "$ECOTRAJ" dataset --robot "$ROBOT" "${config[@]}" --sets "$SETS" --threads "$THREADS" \
  --merge "$shards" --out "$OUT"
