#!/usr/bin/env bash
# The footprint of each shipped profile and of the default configuration, one run each on this
# machine: peak RSS of the process (summary.json memory.peak_rss_mb), SLAM CPU ms per processed
# frame and gate CPU ms per frame (medians, summary.json time.*), every frame kept, no switching,
# and the size of the slamadapt binary with its own libraries. Prints a Markdown table
# (docs/BENCHMARKS.md, "Footprint").
#   tests/bench/footprint.sh [BUILD_DIR] [DATA_DIR]     (defaults build/ci, ../shared/data)
# Each shipped file runs on the source it was made for: fr1_rpy profiles on tum_fr1_rpy_b (the
# folder they were not chosen on), synthetic ones on their scene. The default row is the default
# configuration (--profiles none) over 700 frames of the synthetic scene at 640x480 (a loop: source
# would count its frame cache, ~1.5 MB a frame), and over both shared folders back to back.
set -euo pipefail
build=${1:-build/ci}
data=${2:-../shared/data}
bin=$build/runtime/slamadapt
[ -x "$bin" ] || { echo "footprint.sh: no $bin (build first)" >&2; exit 2; }
[ -d "$data/tum_fr1_rpy_b" ] || { echo "footprint.sh: no $data/tum_fr1_rpy_b" >&2; exit 2; }
scratch=$(mktemp -d)
trap 'rm -rf "$scratch"' EXIT

row() {  # label, then the run's arguments
  local label=$1; shift
  "$bin" run "$@" --gate every --no-switching --quiet --no-plot --out "$scratch/out" >/dev/null 2>"$scratch/err" ||
    { echo "footprint.sh: $label failed: $(tail -1 "$scratch/err")" >&2; exit 1; }
  python3 - "$label" "$scratch/out/summary.json" <<'PY'
import json, sys
s = json.load(open(sys.argv[2]))
t = s["time"]
print(f"| {sys.argv[1]} | {s['frames']['processed']} | {s['memory']['peak_rss_mb']:.0f} | "
      f"{t['slam_cpu_ms_per_frame']['p50']:.1f} | {t['gate_cpu_ms']['p50']:.2f} |")
PY
}

profiles_of() { grep -E '^  - name:' "$1" | sed -E 's/.*name: *"?([^"]*)"?/\1/'; }

echo "| configuration | frames | peak RSS MB | SLAM CPU ms/frame (p50) | gate CPU ms/frame (p50) |"
echo "|---|---|---|---|---|"
row "default configuration, 700 frames synthetic 640x480" --source "synthetic:handheld?frames=700&width=640&height=480" --profiles none
row "default configuration, both folders back to back" --source "concat:tum:$data/tum_fr1_rpy,tum:$data/tum_fr1_rpy_b" --profiles none
for spec in "kinfu-tum-fr1_rpy.yaml|tum:$data/tum_fr1_rpy_b" \
            "kinfu-synthetic-handheld.yaml|synthetic:handheld?frames=240" \
            "kinfu-synthetic-alternating.yaml|synthetic:alternating?frames=240"; do
  file=profiles/shipped/${spec%%|*}
  src=${spec#*|}
  for p in $(profiles_of "$file"); do
    row "${spec%%|*} $p" --source "$src" --profiles "$file" --initial-profile "$p"
  done
done
size=$(find "$bin" "$build" -maxdepth 3 \( -path "$bin" -o -name 'libslamadapt_*.so' \) -not -path '*/plugins/*' \
         -not -path '*/test-scratch/*' -print0 | du -cb --files0-from=- | tail -1 | cut -f1)
echo
echo "slamadapt and its libraries: $(( size / 1024 / 1024 )) MB ($(basename "$build"), $(file -b "$bin" | cut -d, -f1-2))"
