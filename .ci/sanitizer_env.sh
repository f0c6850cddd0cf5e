# Sourced by .ci/run and .ci/fuzz.sh: how the sanitizer build's programs report. Every report is
# fatal (halt_on_error; UBSan is also compiled -fno-sanitize-recover=all), leaks included, with
# the stack printed. LeakSanitizer suppresses only the third-party leaks listed, one commented
# entry each, in tests/fuzz/lsan.supp.
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export ASAN_OPTIONS="halt_on_error=1:detect_leaks=1:check_initialization_order=1:strict_init_order=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
export LSAN_OPTIONS="suppressions=$root/tests/fuzz/lsan.supp:print_suppressions=0"
