#!/usr/bin/env bash
# Builds the fuzz targets with clang + libFuzzer (+ ASan + UBSan; preset `fuzz`, build/fuzz) and runs
# each for SECONDS (default 60). Each fuzzer grows a working corpus in build/fuzz/corpus/NAME (seeded
# from tests/fuzz/corpus/NAME, which it never writes) and saves crashing, leaking or hanging inputs
# in build/fuzz/crashes/NAME/. A crasher worth keeping is copied into tests/fuzz/corpus/NAME/ (CTest
# replays it) after the parser is fixed. Prints one line per fuzzer; exits 1 if any input crashed.
# Usage: scripts/fuzz.sh [SECONDS] [NAMES...]      names as in tests/fuzz/NAME_fuzz.cpp, default all
#   SLAMADAPT_FUZZ_JOBS=N  fuzzers run at once (default 1; they run under nice 19)
#   SLAMADAPT_FUZZ_NO_BUILD=1  run the fuzzers already in build/fuzz (e.g. while it builds others)
#   SLAMADAPT_FUZZ_TIMEOUT=S   an input running longer is saved as a hang (default 60; wall time,
#                              so a loaded machine needs a margin: ASan makes a parser ~50x slower)
#   CMAKE_CXX_COMPILER_LAUNCHER=ccache CMAKE_C_COMPILER_LAUNCHER=ccache   to cache the build
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:-60}
shift || true
case "$seconds" in '' | *[!0-9]*) echo "fuzz.sh: SECONDS must be a whole number, got '$seconds'" >&2; exit 2 ;; esac
names=("$@")
if [ ${#names[@]} -eq 0 ]; then
  for src in tests/fuzz/*_fuzz.cpp; do names+=("$(basename "$src" _fuzz.cpp)"); done
fi
for name in "${names[@]}"; do
  [ -f "tests/fuzz/${name}_fuzz.cpp" ] || { echo "fuzz.sh: no fuzz target tests/fuzz/${name}_fuzz.cpp" >&2; exit 2; }
done
jobs=${SLAMADAPT_FUZZ_JOBS:-1}
command -v clang++ >/dev/null || { echo "fuzz.sh: needs clang++ (Debian: clang, libclang-rt-14-dev)" >&2; exit 2; }

build=build/fuzz
if [ -z "${SLAMADAPT_FUZZ_NO_BUILD:-}" ]; then
  cmake --preset fuzz >/dev/null
  targets=()
  for name in "${names[@]}"; do targets+=("fuzz_$name"); done
  nice cmake --build "$build" -j "${SLAMADAPT_JOBS:-2}" --target "${targets[@]}"
fi
for name in "${names[@]}"; do
  [ -x "$build/tests/fuzz_$name" ] || { echo "fuzz.sh: $build/tests/fuzz_$name is not built" >&2; exit 2; }
done

# What libFuzzer saves as a failure (it also saves slow-unit-* files: slow, not failing).
count_crashers() {
  find "$1" -type f \( -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' \) | wc -l
}

run_one() {
  local name=$1 corpus=$build/corpus/$1 crashes=$build/crashes/$1 log=$build/logs/$1.log
  mkdir -p "$corpus" "$crashes" "$(dirname "$log")"
  # stdin closed so that nothing waits on a terminal. libFuzzer stops at the first crasher.
  local t0=$SECONDS
  ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=1} UBSAN_OPTIONS=${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1} \
    nice -n 19 "$build/tests/fuzz_$name" -max_total_time="$seconds" \
      -timeout="${SLAMADAPT_FUZZ_TIMEOUT:-60}" -print_final_stats=1 \
      -artifact_prefix="$crashes/" "$corpus" "tests/fuzz/corpus/$name" </dev/null >"$log" 2>&1 || true
  local runs found units
  runs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  found=$(count_crashers "$crashes")
  units=$(find "$corpus" -type f | wc -l)
  printf '%-14s %6s s  %10s executions  %3s crashes  corpus %5s  (log %s)\n' \
    "$name" "$((SECONDS - t0))" "${runs:-?}" "$found" "$units" "$log"
}

pids=()
for name in "${names[@]}"; do
  run_one "$name" &
  pids+=($!)
  while [ "$(jobs -rp | wc -l)" -ge "$jobs" ]; do wait -n || true; done
done
wait
crashed=$(count_crashers "$build/crashes")
if [ "$crashed" -ne 0 ]; then
  echo "fuzz.sh: $crashed crashing input(s) in $build/crashes/ (reproduce: $build/tests/fuzz_NAME FILE)" >&2
  exit 1
fi
