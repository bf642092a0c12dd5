#!/usr/bin/env bash
# The include rules of docs/architecture.md, checked on the source tree (CTest: include_rules).
#   check-include-rules.sh ROOT      exit 1 and one line per violation: file:line: rule
#   check-include-rules.sh --self-test   proves that a violation is caught
set -uo pipefail

# folder;project headers it must not include (extended regular expression on the path);why
rules=(
  "base;slamadapt/(runtime|slam|profiles|policies)/;base/ is the bottom: it includes only its own headers"
  "policies;slamadapt/(runtime|slam|profiles)/;policies/ is pure: it includes only its own headers"
  "slam;slamadapt/(runtime|profiles|policies)/;slam/ is below runtime/, profiles/ and policies/"
  "profiles;slamadapt/runtime/;profiles/ is below runtime/"
  "runtime/sources;slamadapt/runtime/(divergence|core|dds|lab)/;sources/ is below the other runtime libraries"
  "runtime/divergence;slamadapt/runtime/(sources|core|dds|lab)/;divergence/ takes frames only"
  "runtime/core;slamadapt/runtime/(report|dds|lab)/;core/ is below report/, dds/ and lab/"
  "runtime/report;slamadapt/runtime/(dds|lab)/;report/ writes what a run did; it does not use dds/ or lab/"
  "runtime/lab;slamadapt/runtime/dds/;lab/ runs studies on sources, divergence, core, slam; not dds"
  "runtime/dds;slamadapt/runtime/lab/;dds/ does not use lab/"
)

check() {
  local root=$1 bad=0
  for rule in "${rules[@]}"; do
    local folder pattern why
    IFS=';' read -r folder pattern why <<<"$rule"
    [ -d "$root/$folder" ] || continue
    while IFS= read -r hit; do
      echo "$hit: $why"
      bad=1
    done < <(grep -rnE --include='*.hpp' --include='*.h' --include='*.cpp' --include='*.c' \
               "^[[:space:]]*#[[:space:]]*include[[:space:]]*[<\"]($pattern)" "$root/$folder" \
             | cut -d: -f1,2 | sed "s#^$root/##")
  done
  return $bad
}

if [ "${1:-}" = "--self-test" ]; then
  tmp=$(mktemp -d)
  trap 'rm -rf "$tmp"' EXIT
  mkdir -p "$tmp/slam/src" "$tmp/policies/src"
  echo '#include "slamadapt/base/frame.hpp"' >"$tmp/slam/src/ok.cpp"
  check "$tmp" >/dev/null || { echo "self-test: a clean tree was refused"; exit 1; }
  echo '#include "slamadapt/runtime/core/runtime.hpp"' >"$tmp/slam/src/bad.cpp"
  out=$(check "$tmp") && { echo "self-test: slam/ including runtime/ was not caught"; exit 1; }
  echo "$out" | grep -q "slam/src/bad.cpp:1" || { echo "self-test: wrong report: $out"; exit 1; }
  echo '#include "slamadapt/slam/pipeline.hpp"' >"$tmp/policies/src/bad.cpp"
  rm "$tmp/slam/src/bad.cpp"
  check "$tmp" >/dev/null && { echo "self-test: policies/ including slam/ was not caught"; exit 1; }
  echo "self-test: violations are caught"
  exit 0
fi

root=${1:?usage: check-include-rules.sh ROOT | --self-test}
if check "$root"; then
  echo "include rules: no violation"
else
  echo "include rules: violations above (see docs/architecture.md)"
  exit 1
fi
