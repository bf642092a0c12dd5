#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine: installs the missing Debian packages, builds, then
#   run   -> runs the main job: `slamadapt run` on the built-in synthetic scene   (Release build)
#   test  -> runs the whole test suite with warnings as errors                      (Release build)
#   asan  -> runs the unit tests and fuzz replays (but the long numeric ones) and the fault / DDS
#            integration tests under AddressSanitizer + UndefinedBehaviorSanitizer (what CI runs)
#   asan-all -> the same build with everything: labels unit, fuzz, integration, and the data tests of
#            bad input and the CLI (CTest presets asan, asan-data); by hand, not yet timed for CI
#   tsan  -> runs the tests of code with threads (sources, core, dds, integration) under
#            ThreadSanitizer, with tests/support/tsan.supp for uninstrumented Cyclone DDS; by hand,
#            not yet run to the end here
#   fuzz  -> scripts/fuzz.sh: clang + libFuzzer, each fuzzer for SLAMADAPT_FUZZ_SECONDS (60)
# Usage: scripts/build.sh run|test|asan|asan-all|tsan|fuzz   (as root, or as a user who can sudo apt-get)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-run}
jobs=${SLAMADAPT_JOBS:-$(nproc)}

scripts/install-deps.sh

case "$mode" in
  run)
    cmake --preset release -DSLAMADAPT_BUILD_TESTS=OFF -DSLAMADAPT_BUILD_BENCHMARKS=OFF >/dev/null
    cmake --build build/release -j "$jobs" --target slamadapt
    ./build/release/runtime/slamadapt run --out build/release/run-synthetic
    ;;
  test)
    cmake --preset ci >/dev/null
    cmake --build build/ci -j "$jobs"
    ctest --preset ci -j "$jobs"
    ;;
  asan)
    # What CI runs (docs/fuzzing.md, "CI time"): the unit tests and fuzz replays but the long numeric
    # ones (they run in the Release stage; under ASan they were 222 of 738 test-seconds), and the
    # integration tests of faults, DDS peers and the DDS bridge (real processes, participants).
    cmake --preset asan >/dev/null
    cmake --build build/asan -j "$jobs" --target slamadapt_unit_tests test_runtime_faults_cli \
      test_dds_bridge test_run_dds
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    ctest --preset asan-unit -j "$jobs" --timeout 300 \
      -E '^(GateEval\.(OneEvaluationRunsMeasuresAndWritesEveryComparison|SegmentsAreStreamsOfTheirOwn)$|Measures/BudgetGate\.HoldsTheKeepFractionOnARealStream/|BudgetGate\.PathSpendsTheBudgetWhereTheCameraMoves$)'
    ctest --preset asan -j "$jobs" --timeout 300 -L integration -R '^(RuntimeFaultsCli|DdsBridge|RunDds)[./]'
    ;;
  asan-all)
    cmake --preset asan >/dev/null
    cmake --build build/asan -j "$jobs"
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    ctest --preset asan -j "$jobs"
    ctest --preset asan-data -j "$jobs"
    ;;
  tsan)
    cmake --preset tsan >/dev/null
    cmake --build build/tsan -j "$jobs"
    TSAN_OPTIONS="suppressions=$PWD/tests/support/tsan.supp:halt_on_error=1:second_deadlock_stack=1" \
      ctest --preset tsan -j "$jobs"
    ;;
  fuzz)
    scripts/fuzz.sh "${SLAMADAPT_FUZZ_SECONDS:-60}"
    ;;
  *)
    echo "usage: scripts/build.sh run|test|asan|asan-all|tsan|fuzz" >&2
    exit 2
    ;;
esac
