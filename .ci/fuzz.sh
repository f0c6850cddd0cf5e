#!/usr/bin/env bash
# Runs every libFuzzer target of tests/fuzz/ for a bounded time, from its committed seed corpus.
#
#   bash .ci/fuzz.sh [BUILD_DIR] [SECONDS_PER_TARGET]     (defaults: build-asan, 60)
#
# BUILD_DIR is a clang build configured with -DECOTRAJ_FUZZ=ON (and, as .ci/run does,
# -DECOTRAJ_SANITIZE=address,undefined); the targets are built there if they are not yet.
# Fails (non-zero) on the first target that crashes, leaks, breaks a sanitizer check, throws
# something other than an ecotraj::Error, runs out of memory or hangs on one input; the input is
# left in BUILD_DIR/fuzz/findings/<target>/ to reproduce with `BUILD_DIR/fuzz/fuzz_<target> FILE`.
# The inputs the run found are kept in BUILD_DIR/fuzz/corpus/<target>/ (not the committed seeds).
set -euo pipefail
cd "$(dirname "$0")/.."
build="${1:-build-asan}"
seconds="${2:-60}"
targets=(robot_loader model_file samples_file dataset_config cli_parse)

cmake --build "$build" -j2 --target "${targets[@]/#/fuzz_}"

source .ci/sanitizer_env.sh
for t in "${targets[@]}"; do
  dict=()
  case "$t" in
    robot_loader) dict=(-dict=tests/fuzz/urdf.dict) ;;
    model_file | dataset_config) dict=(-dict=tests/fuzz/json.dict) ;;
  esac
  work="$build/fuzz/corpus/$t"
  findings="$build/fuzz/findings/$t"
  mkdir -p "$work" "$findings"
  echo "fuzz: $t for ${seconds} s"
  if ! "$build/fuzz/fuzz_$t" "$work" "tests/fuzz/corpus/$t" "${dict[@]}" \
      -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=16384 \
      -artifact_prefix="$findings/" -print_final_stats=1 \
      > "$build/fuzz/$t.log" 2>&1; then
    tail -n 60 "$build/fuzz/$t.log" >&2
    echo "fuzz: $t FAILED; the input is in $findings/ (full log: $build/fuzz/$t.log)" >&2
    exit 1
  fi
  grep -E '^#[0-9]+[[:space:]]+DONE|stat::number_of_executed_units|stat::average_exec_per_sec' \
    "$build/fuzz/$t.log" || true
done
echo "fuzz: all ${#targets[@]} targets ran ${seconds} s each without a finding"
