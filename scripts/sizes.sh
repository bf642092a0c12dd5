#!/usr/bin/env bash
# The sizes docs/architecture.md states: lines of runtime/cli/cmd_run.cpp, the non-test source
# files over 500 lines, and the functions over 80 lines (a function: from a line that opens a body
# at the end of a signature, at column 0 or indented by 2, to the closing brace at that indent).
#   scripts/sizes.sh            the counts
set -euo pipefail
cd "$(dirname "$0")/.."
files=$(git ls-files '*.cpp' '*.hpp' | grep -v '^tests/' | grep -v '^examples/')
echo "cmd_run.cpp: $(wc -l <runtime/cli/cmd_run.cpp) lines"
echo "largest source files (non-test):"
# shellcheck disable=SC2086
wc -l $files | grep -v ' total$' | sort -rn | head -5 | sed 's/^/  /'
echo "source files over 500 lines: $(wc -l $files | grep -v ' total$' | awk '$1 > 500' | wc -l)"
echo "functions over 80 lines:"
# shellcheck disable=SC2086
awk '
  FNR == 1 { depth_open = -1 }
  depth_open < 0 && /^(  )?[A-Za-z_].*\)( const)?( override)?( noexcept)? \{$/ && !/^(  )?(if|for|while|switch|else|do|namespace|struct|class|enum)\b/ {
    match($0, /^ */); indent = RLENGTH; start = FNR; name = $0; depth_open = indent; next
  }
  depth_open >= 0 {
    match($0, /^ */)
    if (RLENGTH == depth_open && substr($0, RLENGTH + 1, 1) == "}") {
      n = FNR - start + 1
      if (n > 80) { sub(/^ */, "", name); printf "  %4d %s:%d %s\n", n, FILENAME, start, substr(name, 1, 70) }
      depth_open = -1
    }
  }' $files | sort -rn
