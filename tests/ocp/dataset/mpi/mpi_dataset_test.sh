#!/usr/bin/env bash
# `mpirun -n 3 ecotraj dataset` against single-process runs (ocp/dataset/mpi/mpi_generate.h):
#   1. SCARA and UR5e grids: samples.csv and meta.json byte-identical to `--threads 1`;
#   2. a rank killed (SIGKILL) mid-run: the job fails, writes no dataset files, keeps the
#      trajectories finished so far; the next mpirun solves only the rest, and the files are
#      byte-identical to the single-process run;
#   3. a rank started with another config fails, named by rank 0, and nothing is written as data;
#   4. --shard under mpirun is refused on every rank.
# Usage: mpi_dataset_test.sh ECOTRAJ MPIEXEC CONFIG_DIR WORK_DIR
set -euo pipefail
ecotraj=$1 mpiexec=$2 configs=$3 work=$4
rm -rf "$work" && mkdir -p "$work" && cd "$work"

# mpirun refuses root unless told; CI runs as root. --oversubscribe: 3 ranks on 2 cores.
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
export OMPI_MCA_rmaps_base_oversubscribe=1
# In the sanitizer build, LeakSanitizer is off in the MPI ranks only: Open MPI leaks at
# MPI_Finalize from components it has already unloaded (their frames are "<unknown module>", so no
# suppression can name them). AddressSanitizer and UBSan stay on in the ranks, and every
# single-process run here keeps the leak check.
rank_env=(env "ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0")
ranks() { "${rank_env[@]}" "$mpiexec" --oversubscribe -n 3 "$@"; }
fail() { echo "FAIL: $*" >&2; exit 1; }
same() {  # same DIR_A DIR_B
  cmp "$1/samples.csv" "$2/samples.csv" || fail "samples.csv of $2 differs from $1"
  cmp "$1/meta.json" "$2/meta.json" || fail "meta.json of $2 differs from $1"
}

for robot in scara ur5e; do
  "$ecotraj" dataset --robot $robot --config "$configs/${robot}_grid.json" --sets grid \
    --threads 1 --out single_$robot > /dev/null 2>&1 || fail "single-process $robot run"
  ranks "$ecotraj" dataset --robot $robot --config "$configs/${robot}_grid.json" --sets grid \
    --out ranks_$robot > out_$robot.txt 2> err_$robot.txt || { cat err_$robot.txt; fail "mpirun $robot"; }
  grep -q "on 3 ranks; files written to ranks_$robot" out_$robot.txt || { cat out_$robot.txt; fail "summary"; }
  [ "$(grep -c "trajectories, " out_$robot.txt)" = 1 ] || fail "only rank 0 prints the summary"
  same single_$robot ranks_$robot
  echo "ok: $robot grid on 3 ranks is byte-identical to one process"
done

# A rank killed mid-run, then resumed.
config="$configs/scara_resume.json"
"$ecotraj" dataset --robot scara --config "$config" --sets grid --threads 2 --out reference \
  > reference.txt 2>&1 || fail "reference run"
total=$(sed -n 's/^scara grid: \([0-9]*\) trajectories.*/\1/p' reference.txt)
ranks "$ecotraj" dataset --robot scara --config "$config" --sets grid --out resumed \
  > killed_out.txt 2> killed_err.txt &
job=$!
victim=""
for _ in $(seq 1 3000); do  # up to 30 s for a few stored trajectories
  stored=$(ls resumed/.partial 2>/dev/null | grep -c '^traj_.*\.json$' || true)
  if [ "$stored" -ge 3 ]; then
    for p in /proc/[0-9]*; do
      if { tr '\0' '\n' < "$p/environ"; } 2>/dev/null | grep -qx 'OMPI_COMM_WORLD_RANK=1' &&
         { tr '\0' ' ' < "$p/cmdline"; } 2>/dev/null | grep -q -- '--out resumed'; then
        victim=${p#/proc/}
        break
      fi
    done
    [ -n "$victim" ] && break
  fi
  sleep 0.01
done
[ -n "$victim" ] || { kill "$job" 2>/dev/null; fail "rank 1 was not found while the job ran"; }
kill -9 "$victim"
if wait "$job"; then fail "the job with a killed rank exited 0"; fi
[ ! -e resumed/samples.csv ] && [ ! -e resumed/meta.json ] || fail "a killed job wrote dataset files"
kept=$(ls resumed/.partial | grep -c '^traj_.*\.json$' || true)
[ "$kept" -ge 3 ] && [ "$kept" -lt "$total" ] || fail "kept $kept of $total trajectories"
ranks "$ecotraj" dataset --robot scara --config "$config" --sets grid --out resumed \
  > resumed.txt 2> resumed_err.txt || { cat resumed_err.txt; fail "resumed run"; }
solved=$(sed -n 's/.*; \([0-9]*\) solved in this run.*/\1/p' resumed.txt)
[ "$solved" = $((total - kept)) ] || fail "resumed run solved $solved, expected $((total - kept))"
same reference resumed
[ ! -e resumed/.partial ] || fail "the partial store is left after completion"
echo "ok: killed rank 1 after $kept of $total; the resumed run solved $solved; byte-identical"

# A rank with another dataset (an MPMD launch: rank 1 reads another config).
if "${rank_env[@]}" "$mpiexec" --oversubscribe \
     -n 2 "$ecotraj" dataset --robot scara --config "$configs/scara_grid.json" --sets grid --out mixed : \
     -n 1 "$ecotraj" dataset --robot scara --config "$configs/scara_resume.json" --sets grid --out mixed \
     > mixed.txt 2>&1; then
  fail "a job whose ranks have different datasets exited 0"
fi
grep -q "rank 2 has another dataset than rank 0" mixed.txt || { cat mixed.txt; fail "message"; }
[ ! -e mixed/samples.csv ] && [ ! -e mixed/meta.json ] || fail "a failed job wrote dataset files"
echo "ok: a rank with another dataset is refused by name"

# --shard is for separate runs.
if ranks "$ecotraj" dataset --robot scara --config "$configs/scara_grid.json" --sets grid \
     --shard 0/2 --out refused > refused.txt 2>&1; then
  fail "--shard under mpirun was accepted"
fi
[ "$(grep -c -- "--shard and --merge are for separate runs" refused.txt)" -ge 1 ] || { cat refused.txt; fail "message"; }
[ ! -e refused ] || fail "a refused run created its --out"
echo "ok: --shard under mpirun is refused"
