#!/usr/bin/env bash
# Behaviour unchanged across a refactoring: four runs whose frames.csv must be identical in every
# column but the timings (decision_latency_ms, gate_work_ms, slam_ms, pose_latency_ms, and energy_j,
# which is the measured SLAM time at the battery's power for a profile without measured metrics).
#   scripts/same-frames.sh record DIR [BUILD]   runs them with BUILD's slamadapt (build/release)
#   scripts/same-frames.sh compare DIR_A DIR_B  exit 1 and the first differing rows on a difference
# The runs: the default demo; on tum_fr1_rpy (SLAMADAPT_DATA_DIR, default ../shared/data beside the
# checkout) a path-rule budget run, a threshold-rule budget run (both with the pipeline's defaults
# and a fixed battery: a simulated one would be charged measured time) and a run with no flag (the
# shipped fr1_rpy profile file chooses the gate and the switcher). Record before, record after,
# compare.
set -euo pipefail
cd "$(dirname "$0")/.."
data=${SLAMADAPT_DATA_DIR:-$PWD/../shared/data}
runs=(demo path threshold file)

args_of() {
  local fr1="tum:$data/tum_fr1_rpy"
  case "$1" in
    demo) echo "" ;;
    path) echo "--source $fr1 --profiles none --battery fixed:1 --gate budget:align@path --keep-fraction 0.5" ;;
    threshold) echo "--source $fr1 --profiles none --battery fixed:1 --gate budget:photometric --keep-fraction 0.33" ;;
    file) echo "--source $fr1" ;;
  esac
}

case "${1:-}" in
  record)
    dir=${2:?usage: same-frames.sh record DIR [BUILD]}
    bin=${3:-build/release}/runtime/slamadapt
    [ -x "$bin" ] || { echo "same-frames: no $bin (build first)" >&2; exit 2; }
    [ -d "$data/tum_fr1_rpy" ] || { echo "same-frames: no $data/tum_fr1_rpy" >&2; exit 2; }
    for r in "${runs[@]}"; do
      # shellcheck disable=SC2046
      "$bin" run $(args_of "$r") --quiet --no-plot -o "$dir/$r" >"$dir.$r.log" 2>&1 ||
        { echo "same-frames: run $r failed (see $dir.$r.log)" >&2; exit 1; }
      echo "same-frames: recorded $r: $(($(wc -l <"$dir/$r/frames.csv") - 1)) rows"
    done
    ;;
  compare)
    a=${2:?usage: same-frames.sh compare DIR_A DIR_B}
    b=${3:?usage: same-frames.sh compare DIR_A DIR_B}
    bad=0
    for r in "${runs[@]}"; do
      # Blank the timing columns (named in the header), then compare whole files.
      strip='NR == 1 { for (i = 1; i <= NF; i++) if ($i ~ /^(decision_latency_ms|gate_work_ms|slam_ms|pose_latency_ms|energy_j)$/) t[i] = 1 }
             { for (i in t) $i = ""; print }'
      if diff <(awk -F, -v OFS=, "$strip" "$a/$r/frames.csv") \
              <(awk -F, -v OFS=, "$strip" "$b/$r/frames.csv") >"$b.$r.diff"; then
        echo "same-frames: $r identical but timings ($(($(wc -l <"$a/$r/frames.csv") - 1)) rows)"
      else
        echo "same-frames: $r DIFFERS:"; head -8 "$b.$r.diff"; bad=1
      fi
    done
    exit $bad
    ;;
  *) echo "usage: same-frames.sh record DIR [BUILD] | compare DIR_A DIR_B" >&2; exit 2 ;;
esac
