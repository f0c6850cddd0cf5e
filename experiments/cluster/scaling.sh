#!/usr/bin/env bash
# Dataset generation time against parallelism on this machine: the dense UR5e grid
# (ur5e_dense.json, 4 x 4 x 4 start and goal positions, both tf values) generated from scratch
# with 1 thread, 2 threads, and `mpirun -n 2` (one thread per rank), and, for the machine's own
# ceiling, as two independent single-thread processes at once (`--shard 0/2` and `1/2`, not
# merged: no communication, no shared process), ROUNDS times (default 3)
# interleaved, so that a drift of the machine's own speed falls on every run alike; prints a
# Markdown table per run: wall time per round, the median, the per-task cost (median wall x
# workers / tasks), CPU time (user + sys, median), and the parallel efficiency of each round
# against that round's 1-thread run, with the median. Checks that the threads and MPI runs wrote
# byte-identical files. A cluster run of T tasks on R ranks takes about T x (per-task cost) / R.
# Usage: [ROUNDS=3] experiments/cluster/scaling.sh [ECOTRAJ] [WORK_DIR] [CONFIG]
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
ecotraj=${1:-$here/../../build/ecotraj}
work=${2:-out/scaling}
config=${3:-$here/ur5e_dense.json}
rounds=${ROUNDS:-3}
mpirun=$(command -v mpirun || true)
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
rm -rf "$work" && mkdir -p "$work"
: > "$work/times.txt"

run() {  # run ROUND NAME WORKERS COMMAND...
  local round=$1 name=$2 workers=$3
  shift 3
  local out=$work/$name.$round
  local start end
  start=$(date +%s%N)
  TIMEFORMAT='%U %S'
  { time "$@" --robot ur5e --config "$config" --sets grid --out "$out" > "$out.txt" \
      2> /dev/null; } 2> "$out.cpu"
  end=$(date +%s%N)
  local tasks cpu
  tasks=$(sed -n 's/.*; \([0-9]*\) solved in this run.*/\1/p' "$out.txt" | awk '{t += $1} END {print t}')
  cpu=$(awk '{printf "%.1f", $1 + $2}' "$out.cpu")
  echo "$round $name $workers $tasks $(( (end - start) / 1000000 )) $cpu" >> "$work/times.txt"
  if [ "$name" = shards2 ]; then
    rm -rf "$out"
  elif [ "$name" != threads1 ]; then
    cmp -s "$work/threads1.$round/samples.csv" "$out/samples.csv" &&
      cmp -s "$work/threads1.$round/meta.json" "$out/meta.json" ||
      { echo "FAIL: $name wrote other files than threads1" >&2; exit 1; }
    rm -rf "$out"
  fi
}

two_shards() {  # two_shards ARGS... --out DIR: both halves at once, into DIR/0 and DIR/1
  local args=("${@:1:$#-2}") out=${*: -1}
  "$ecotraj" dataset --threads 1 --shard 0/2 "${args[@]}" --out "$out/0" &
  local first=$!
  "$ecotraj" dataset --threads 1 --shard 1/2 "${args[@]}" --out "$out/1"
  wait "$first"
}

for ((r = 1; r <= rounds; ++r)); do
  run "$r" threads1 1 "$ecotraj" dataset --threads 1
  run "$r" threads2 2 "$ecotraj" dataset --threads 2
  if [ -n "$mpirun" ]; then run "$r" mpi2 2 "$mpirun" -n 2 "$ecotraj" dataset; fi
  run "$r" shards2 2 two_shards
  rm -rf "$work/threads1.$r"
done

echo "| run | workers | tasks | wall per round (s) | median wall (s) | per-task cost (ms x workers) | CPU (s) | efficiency per round | median efficiency |"
echo "|---|---|---|---|---|---|---|---|---|"
awk '
  function median(list,   a, n, i, j, t) {
    n = split(list, a, " ")
    for (i = 1; i <= n; ++i) for (j = i + 1; j <= n; ++j) if (a[j] + 0 < a[i] + 0) { t = a[i]; a[i] = a[j]; a[j] = t }
    return n % 2 ? a[(n + 1) / 2] : (a[n / 2] + a[n / 2 + 1]) / 2
  }
  { round[NR] = $1; name[NR] = $2; workers[$2] = $3; tasks[$2] = $4; ms[$2, $1] = $5
    cpu[$2] = cpu[$2] " " $6; if (!($2 in seen)) { seen[$2] = 1; order[++names] = $2 } }
  END {
    for (k = 1; k <= names; ++k) {
      n = order[k]; walls = ""; effs = ""; wlist = ""; elist = ""
      for (r = 1; ms[n, r] != ""; ++r) {
        walls = walls (r > 1 ? ", " : "") sprintf("%.1f", ms[n, r] / 1000); wlist = wlist " " ms[n, r]
        e = 100 * ms["threads1", r] / (workers[n] * ms[n, r])
        effs = effs (r > 1 ? ", " : "") sprintf("%.0f %%", e); elist = elist " " e
      }
      m = median(wlist)
      printf "| %s | %d | %d | %s | %.1f | %.2f | %.1f | %s | %.0f %% |\n", n, workers[n], tasks[n],
             walls, m / 1000, m * workers[n] / tasks[n], median(cpu[n]), effs, median(elist)
    }
  }' "$work/times.txt"
echo "(threads2 and mpi2 byte-identical to threads1 in every round; shards2 not merged; $(nproc) cores, $(date -u +%Y-%m-%d))"
