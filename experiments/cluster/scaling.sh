#!/usr/bin/env bash
# Dataset generation time against parallelism on this machine: the dense UR5e grid
# (ur5e_dense.json, 4 x 4 x 4 start and goal positions, both tf values) generated from scratch
# with 1 thread, 2 threads, and `mpirun -n 2` (one thread per rank); prints a Markdown table of
# wall time, per-task cost (wall x workers / tasks) and parallel efficiency against 1 thread,
# and checks that every run wrote byte-identical files. A cluster run of T tasks on R ranks
# takes about T x (per-task cost) / R.
# Usage: experiments/cluster/scaling.sh [ECOTRAJ] [WORK_DIR] [CONFIG]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
ecotraj=${1:-$here/../../build/ecotraj}
work=${2:-out/scaling}
config=${3:-$here/ur5e_dense.json}
mpirun=$(command -v mpirun || true)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
rm -rf "$work" && mkdir -p "$work"

run() {  # run NAME WORKERS COMMAND...
  local name=$1 workers=$2
  shift 2
  local start end
  start=$(date +%s%N)
  "$@" --robot ur5e --config "$config" --sets grid --out "$work/$name" > "$work/$name.txt" 2> /dev/null
  end=$(date +%s%N)
  local tasks
  tasks=$(sed -n 's/.*; \([0-9]*\) solved in this run.*/\1/p' "$work/$name.txt")
  echo "$name $workers $tasks $(( (end - start) / 1000000 ))" >> "$work/times.txt"  # ms
}

run threads1 1 "$ecotraj" dataset --threads 1
run threads2 2 "$ecotraj" dataset --threads 2
if [ -n "$mpirun" ]; then run mpi2 2 "$mpirun" -n 2 "$ecotraj" dataset; fi

for name in threads2 mpi2; do
  [ -d "$work/$name" ] || continue
  cmp -s "$work/threads1/samples.csv" "$work/$name/samples.csv" &&
    cmp -s "$work/threads1/meta.json" "$work/$name/meta.json" ||
    { echo "FAIL: $name wrote other files than threads1" >&2; exit 1; }
done

echo "| run | workers | tasks | wall (s) | per-task cost (ms x workers) | efficiency |"
echo "|---|---|---|---|---|---|"
base=$(awk '$1 == "threads1" {print $4}' "$work/times.txt")
while read -r name workers tasks ms; do
  awk -v n="$name" -v w="$workers" -v t="$tasks" -v m="$ms" -v b="$base" 'BEGIN {
    printf "| %s | %d | %d | %.1f | %.2f | %.0f %% |\n", n, w, t, m / 1000, m * w / t, 100 * b / (w * m)
  }'
done < "$work/times.txt"
echo "(byte-identical files in every run; $(nproc) cores, $(date -u +%Y-%m-%d))"
