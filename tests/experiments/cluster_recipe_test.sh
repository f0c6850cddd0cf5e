#!/usr/bin/env bash
# The Slurm recipes of experiments/cluster/ run outside Slurm with the variables Slurm would set:
#   dataset_array.sbatch as array tasks 1, 2, 3 (SLURM_ARRAY_TASK_MIN = 1, COUNT = 3), then
#   dataset_merge.sbatch: the dataset byte-identical to a single-process run, each task solved
#   once; a task id outside the array and a missing SLURM_ARRAY_TASK_COUNT are refused;
#   dataset_mpi.sbatch (when an MPI launcher is given): byte-identical as well.
# Usage: cluster_recipe_test.sh ECOTRAJ SOURCE_DIR CONFIG WORK_DIR [MPIEXEC_DIR]
set -euo pipefail
ecotraj=$1 source=$2 config=$3 work=$4 mpi_dir=${5:-}
rm -rf "$work" && mkdir -p "$work" && cd "$work"
fail() { echo "FAIL: $*" >&2; exit 1; }
unset SLURM_ARRAY_TASK_ID SLURM_ARRAY_TASK_MIN SLURM_ARRAY_TASK_COUNT SLURM_CPUS_PER_TASK
export ROBOT=scara CONFIG=$config SETS=grid ECOTRAJ=$ecotraj OUT=$work/out/dataset

"$ecotraj" dataset --robot scara --config "$config" --sets grid --threads 1 --out single \
  > single.txt 2>&1 || fail "single-process run"
total=$(sed -n 's/^scara grid: \([0-9]*\) trajectories.*/\1/p' single.txt)

sum=0
for id in 1 2 3; do
  SLURM_ARRAY_TASK_ID=$id SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_COUNT=3 SLURM_CPUS_PER_TASK=2 \
    bash "$source/experiments/cluster/dataset_array.sbatch" > shard_$id.txt 2>&1 ||
    { cat shard_$id.txt; fail "array task $id"; }
  grep -q "partial (shard)" shard_$id.txt || { cat shard_$id.txt; fail "array task $id wrote files"; }
  solved=$(sed -n 's/.*; \([0-9]*\) solved in this run.*/\1/p' shard_$id.txt)
  sum=$((sum + solved))
done
[ "$sum" = "$total" ] || fail "the array tasks solved $sum tasks, the grid has $total"
bash "$source/experiments/cluster/dataset_merge.sbatch" > merge.txt 2>&1 || { cat merge.txt; fail "merge"; }
grep -q "; 0 solved in this run" merge.txt || { cat merge.txt; fail "the merge solved tasks again"; }
cmp single/samples.csv out/dataset/samples.csv || fail "samples.csv differs"
cmp single/meta.json out/dataset/meta.json || fail "meta.json differs"
echo "ok: 3 array tasks ($sum tasks) + merge are byte-identical to one process"

if SLURM_ARRAY_TASK_ID=4 SLURM_ARRAY_TASK_MIN=1 SLURM_ARRAY_TASK_COUNT=3 \
   bash "$source/experiments/cluster/dataset_array.sbatch" > outside.txt 2>&1; then
  fail "an array task outside the array was accepted"
fi
grep -q "SLURM_ARRAY_TASK_ID - SLURM_ARRAY_TASK_MIN = 3 is not in \[0, SLURM_ARRAY_TASK_COUNT = 3)" \
  outside.txt || { cat outside.txt; fail "message of a task outside the array"; }
if SLURM_ARRAY_TASK_ID=0 bash "$source/experiments/cluster/dataset_array.sbatch" > nocount.txt 2>&1; then
  fail "an array task without SLURM_ARRAY_TASK_COUNT was accepted"
fi
grep -q "SLURM_ARRAY_TASK_COUNT is not set" nocount.txt || { cat nocount.txt; fail "message"; }
echo "ok: array tasks outside the array or without a count are refused"

if [ -n "$mpi_dir" ]; then
  export PATH="$mpi_dir:$PATH" OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
  # Outside Slurm, mpirun starts one rank per core.
  # LeakSanitizer off in the MPI ranks of the sanitizer build (tests/ocp/dataset/mpi/
  # mpi_dataset_test.sh says why); the single-process runs above keep it.
  ASAN_OPTIONS="${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0" \
    OUT=$work/out/mpi bash "$source/experiments/cluster/dataset_mpi.sbatch" > mpi.txt 2>&1 ||
    { cat mpi.txt; fail "dataset_mpi.sbatch"; }
  if [ "$(nproc)" -ge 2 ]; then
    grep -q " on $(nproc) ranks; files written to" mpi.txt || { cat mpi.txt; fail "not run on ranks"; }
  fi
  cmp single/samples.csv out/mpi/samples.csv || fail "MPI samples.csv differs"
  cmp single/meta.json out/mpi/meta.json || fail "MPI meta.json differs"
  echo "ok: dataset_mpi.sbatch is byte-identical to one process"
fi
