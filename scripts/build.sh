#!/usr/bin/env bash
# One entry point for a fresh Debian 12 machine: installs the missing Debian packages, builds, then
#   run   -> runs the main job: `slamadapt run` on the built-in synthetic scene   (Release build)
#   test  -> runs the whole test suite with warnings as errors                      (Release build)
#   asan  -> under AddressSanitizer + UndefinedBehaviorSanitizer (-O1 -g1): the unit tests, fuzz
#            replays, integration tests (DDS, CLI, faults: real processes and participants) and
#            the data tests of bad input and the CLI, but five long numeric runs of code the other
#            tests cover (they run in the Release stage; list below). What CI runs.
#   asan-all -> the same build and every one of those tests, the five included
#   tsan  -> under ThreadSanitizer (-O1 -g1): the tests of code with threads (sources, core, dds,
#            integration), TBB on one thread, tests/support/tsan.supp for uninstrumented
#            libraries (each entry says why). What CI runs.
#   fuzz  -> scripts/fuzz.sh: clang + libFuzzer, each fuzzer for SLAMADAPT_FUZZ_SECONDS (60)
# Usage: scripts/build.sh run|test|asan|asan-all|tsan|fuzz   (as root, or as a user who can sudo apt-get)
set -euo pipefail
cd "$(dirname "$0")/.."
mode=${1:-run}
jobs=${SLAMADAPT_JOBS:-$(nproc)}

scripts/install-deps.sh

# Long numeric runs left to the Release stage by the sanitizer stages (docs/fuzzing.md, "CI time"):
# two gate evaluations, the budget gate on real frames (parameterised, and the path rule), the demo
# run and the calibration run: 720 of the 1,300 test-seconds under ASan, code that shorter tests
# run under the sanitizers too.
long='^(GateEval\.(OneEvaluationRunsMeasuresAndWritesEveryComparison|SegmentsAreStreamsOfTheirOwn)|Measures/BudgetGate\.HoldsTheKeepFractionOnARealStream/.*|BudgetGate\.PathSpendsTheBudgetWhereTheCameraMoves|DemoRun\..*|LibraryPath\..*|RunCalibration\.MillimetreFolderWithItsCalibrationMatchesTheTumConversion)$'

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
  asan|asan-all)
    cmake --preset asan >/dev/null
    cmake --build build/asan -j "$jobs"
    export ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
    export LSAN_OPTIONS="suppressions=$PWD/tests/support/lsan.supp"
    # Also left to the Release stage: the live DDS run whose ATE depends on how many frames SLAM
    # keeps up with (under ASan on a busy machine 52 of 87 frames, 0.061 m; it passes at 0.05 m
    # when idle). The tsan stage leaves it out for the same reason.
    if [ "$mode" = asan-all ]; then skip='^$'; else skip="$long|^DdsCameraInfo\.ADdsSourceWithCameraInfoRunsSlam\$"; fi
    ctest --preset asan -j "$jobs" --timeout 600 -E "$skip"
    ctest --preset asan-data -j "$jobs" --timeout 600
    ;;
  tsan)
    cmake --preset tsan >/dev/null
    cmake --build build/tsan -j "$jobs"
    # Also left to the other stages: a live DDS run whose assertions are on throughput and ATE
    # (SLAM under TSan is too slow for the camera's rate: 33 of 40 frames, 0.052 m).
    TSAN_OPTIONS="suppressions=$PWD/tests/support/tsan.supp:halt_on_error=1:second_deadlock_stack=1" \
      ctest --preset tsan -j "$jobs" --timeout 600 \
      -E "$long|^DdsCameraInfo\.ADdsSourceWithCameraInfoRunsSlam\$"
    ;;
  fuzz)
    scripts/fuzz.sh "${SLAMADAPT_FUZZ_SECONDS:-60}"
    ;;
  *)
    echo "usage: scripts/build.sh run|test|asan|asan-all|tsan|fuzz" >&2
    exit 2
    ;;
esac
