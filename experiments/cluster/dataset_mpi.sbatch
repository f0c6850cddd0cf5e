#!/usr/bin/env bash
# A dataset in one Slurm job on MPI ranks: rank 0 hands the tasks out one at a time and writes
# the dataset (ocp/dataset/mpi/mpi_generate.h); if the job ends early, submitting it again
# resumes. Settings as dataset_array.sbatch (ROBOT, CONFIG, OUT, SETS, ECOTRAJ).
#
#   sbatch --ntasks=64 experiments/cluster/dataset_mpi.sbatch
#SBATCH --job-name=ecotraj-dataset-mpi
#SBATCH --ntasks=16
#SBATCH --cpus-per-task=1
#SBATCH --time=02:00:00
#SBATCH --output=ecotraj-dataset-mpi-%j.log
set -euo pipefail
ROBOT=${ROBOT:-ur5e}
OUT=${OUT:-out/$ROBOT/dataset}
SETS=${SETS:-grid,inside,outside}
ECOTRAJ=${ECOTRAJ:-ecotraj}
config=()
if [ -n "${CONFIG:-}" ]; then config=(--config "$CONFIG"); fi

# Open MPI's mpirun takes the ranks and hosts from the Slurm allocation.
exec mpirun "$ECOTRAJ" dataset --robot "$ROBOT" "${config[@]}" --sets "$SETS" --out "$OUT"
