#!/bin/bash
# docs/results-fr1_rpy.md: (a) every frame, (b) 1-in-3 throttle, (c) gate at equal count, (d) gate +
# switching with the shipped profiles; offline and in real time. Prints one line per run.
#   scripts/gate-vs-throttle-fr1_rpy.sh [BUILD_DIR] [OUT_DIR]     (defaults: build/release, /tmp/gate-fr1_rpy)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
S="${1:-$here/build/release}/runtime/slamadapt"
out="${2:-/tmp/gate-fr1_rpy}"
data="${SLAMADAPT_DATA_DIR:-$here/../shared/data}/tum_fr1_rpy"
P="$here/profiles/shipped/kinfu-tum-fr1_rpy.yaml"
TAU="${TAU:-0.065}"
mkdir -p "$out"
for mode in off rt; do
  R=""; [ "$mode" = rt ] && R="--realtime"
  C="--source tum:$data --battery fixed:1 --quiet --no-plot $R"
  "$S" run $C --profiles none --no-switching --gate every --out "$out/${mode}_a" > /dev/null
  "$S" run $C --profiles none --no-switching --gate fixed:3 --out "$out/${mode}_b" > /dev/null
  "$S" run $C --profiles none --no-switching --law constant --backlog-weight 0 \
    --tau-i "$TAU" --tau-d "$TAU" --out "$out/${mode}_c" > /dev/null
  "$S" run $C --profiles "$P" --out "$out/${mode}_d" > /dev/null
done
python3 - "$out" <<'PY'
import json, sys
for mode in ['off', 'rt']:
    for r in 'abcd':
        d = f'{sys.argv[1]}/{mode}_{r}'
        j = json.load(open(d + '/summary.json'))
        f, a, t = j['frames'], j.get('accuracy') or {}, j['time']
        print(f'{mode}_{r}: kept {f["kept"]} processed {f["processed"]} lost {f["tracking_lost"]} '
              f'slam-queue drops {f["dropped"]["slam_queue_full"]} ATE {a.get("ate_rmse_m", float("nan")):.4f} '
              f'RPE {a.get("rpe_rmse_m", float("nan")):.4f} SLAM total {t["slam_ms_per_frame"]["total"] / 1000:.1f} s '
              f'switches {j["switches"]}')
PY
