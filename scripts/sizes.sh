#!/usr/bin/env bash
# The sizes docs/architecture.md states: lines of runtime/cli/cmd_run.cpp, the largest non-test
# source files and those over 500 lines, and the functions over 80 lines. A function is a brace
# block opened outside any other function and not by namespace, class, struct, enum, union or an
# initializer (`= {`); its length runs from the line of its signature's start to its closing brace.
# Strings, characters and comments are blanked first.
#   scripts/sizes.sh
set -euo pipefail
cd "$(dirname "$0")/.."
mapfile -t files < <(git ls-files -co --exclude-standard '*.cpp' '*.hpp' | grep -v -e '^tests/' -e '^examples/')
echo "cmd_run.cpp: $(wc -l <runtime/cli/cmd_run.cpp) lines"
echo "largest source files (non-test):"
wc -l "${files[@]}" | grep -v ' total$' | sort -rn | head -5 | sed 's/^/  /'
echo "source files over 500 lines: $(wc -l "${files[@]}" | grep -v ' total$' | awk '$1 > 500' | wc -l)"
echo "functions over 80 lines:"
awk '
  FNR == 1 { depth = 0; fdepth = -1; incomment = 0; text = ""; textstart = 1 }
  {
    line = $0
    if (incomment) { if (sub(/^.*\*\//, "", line)) incomment = 0; else line = "" }
    gsub(/\/\*.*\*\//, "", line)
    if (sub(/\/\*.*$/, "", line)) incomment = 1
    gsub(/"([^"\\]|\\.)*"/, "\"\"", line); gsub(/'\''([^'\''\\]|\\.)*'\''/, "0", line)
    sub(/\/\/.*$/, "", line)
    if (line ~ /^[ \t]*#/) line = ""
    for (i = 1; i <= length(line); i++) {
      c = substr(line, i, 1)
      if (c == "{") {
        if (fdepth < 0 && text !~ /(^|[^A-Za-z_])(namespace|class|struct|enum|union)([^A-Za-z_]|$)/ && text !~ /=[ \t]*$/ && text ~ /\)/) {
          fdepth = depth; fstart = textstart; fname = text
        }
        depth++; text = ""; textstart = FNR
      } else if (c == "}") {
        depth--
        if (fdepth >= 0 && depth == fdepth) {
          n = FNR - fstart + 1
          if (n > 80) { gsub(/[ \t]+/, " ", fname); printf "  %4d %s:%d %s\n", n, FILENAME, fstart, substr(fname, 1, 60) }
          fdepth = -1
        }
        text = ""; textstart = FNR + 1
      } else if (c == ";") {
        text = ""; textstart = FNR + 1
      } else {
        if (text == "" && c ~ /[ \t]/) continue
        if (text == "") textstart = FNR
        text = text c
      }
    }
    if (text != "") text = text " "
  }' "${files[@]}" | sort -rn
