#!/bin/bash
# docs/results-profiles.md, "The envelope table": on one recording, the default at every frame, fixed
# configurations at every frame, under the budget gate and under the 1-in-K throttle at each phase,
# each shipped single profile, and the adaptive run (the shipped fr1_rpy profiles, switching) at a
# few budgets; each row REPS times (the
# SLAM CPU figure is the minimum, ATE the median); then, for each row, the envelope of the fixed
# configurations at equal SLAM CPU (+10 %): the lowest ATE among fixed rows whose CPU is at most 1.1
# times the row's. Prints a Markdown table.
#   scripts/envelope.sh [BUILD_DIR] [OUT_DIR] [SOURCE] [REPS] [EXTRA_RUN_FLAGS...]
#   defaults: build/release, /tmp/envelope, tum:$DATA/tum_fr1_rpy_b, 3; e.g. EXTRA "--realtime";
#   REPS 0 prints the table again from the runs already in OUT_DIR; PROFILES=FILE judges that file
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
S="${1:-$here/build/release}/runtime/slamadapt"
out="${2:-/tmp/envelope}"
data="${SLAMADAPT_DATA_DIR:-$here/../shared/data}"
src="${3:-tum:$data/tum_fr1_rpy_b}"
reps="${4:-3}"
shift $(( $# < 4 ? $# : 4 ))
extra=("$@")
# The profile file judged (PROFILES=FILE for another, e.g. a make-profiles front).
P="${PROFILES:-$here/profiles/shipped/kinfu-tum-fr1_rpy.yaml}"
A="--set compute_size_ratio=4 --set volume_resolution=128 --set icp_iterations_l0=4 \
--set icp_iterations_l1=3 --set icp_iterations_l2=3 --set bilateral_filter=false"
B="--set compute_size_ratio=2 --set volume_resolution=128"
# name|kind|flags   (kind: fixed rows make the envelope; the file's singles and adaptive rows are
# judged against it, and adaptive rows against the best single too)
rows=(
  "default, every frame|fixed|--profiles none --gate every"
  "A, every frame|fixed|--profiles none --gate every $A"
  "A, gate 1/2|fixed|--profiles none --keep-fraction 0.5 $A"
  "A, gate 1/3|fixed|--profiles none --keep-fraction 0.3333333333 $A"
  "A, gate 1/4|fixed|--profiles none --keep-fraction 0.25 $A"
  "A, throttle 1 in 2 phase 0|fixed|--profiles none --gate fixed:2:0 $A"
  "A, throttle 1 in 2 phase 1|fixed|--profiles none --gate fixed:2:1 $A"
  "A, throttle 1 in 3 phase 0|fixed|--profiles none --gate fixed:3:0 $A"
  "A, throttle 1 in 3 phase 1|fixed|--profiles none --gate fixed:3:1 $A"
  "A, throttle 1 in 3 phase 2|fixed|--profiles none --gate fixed:3:2 $A"
  "B, every frame|fixed|--profiles none --gate every $B"
  "B, gate 1/2|fixed|--profiles none --keep-fraction 0.5 $B"
  "B, gate 1/3|fixed|--profiles none --keep-fraction 0.3333333333 $B"
)
for name in $(grep -E '^  - name: ' "$P" | sed -E 's/.*"(.*)"/\1/'); do
  rows+=("single $name|single|--profiles $P --initial-profile $name --no-switching")
done
rows+=(
  "adaptive, no target|adaptive|--profiles $P"
  "adaptive, --frame-budget-ms 14|adaptive|--profiles $P --frame-budget-ms 14"
  "adaptive, --target-ate 0.038|adaptive|--profiles $P --target-ate 0.038"
  "adaptive, --target-ate 0.03|adaptive|--profiles $P --target-ate 0.03"
)
mkdir -p "$out"
[ "$reps" -gt 0 ] && : > "$out/rows.txt"
for rep in $(seq 1 "$reps"); do
  for i in "${!rows[@]}"; do
    IFS='|' read -r name kind flags <<< "${rows[$i]}"
    dir="$out/row$i-rep$rep"
    # shellcheck disable=SC2086
    "$S" run --source "$src" --battery fixed:1 --quiet --no-plot $flags "${extra[@]}" \
      --out "$dir" > "$dir.log" 2>&1 || echo "row $i ($name) failed: $dir.log" >&2
    echo "$i|$name|$kind|$dir" >> "$out/rows.txt"
    echo "rep $rep/$reps row $((i + 1))/${#rows[@]}: $name" >&2
  done
done
python3 - "$out/rows.txt" "$src" <<'PY'
import json, statistics, sys
from collections import defaultdict
runs = defaultdict(list)
meta = {}
reps = defaultdict(int)
for line in open(sys.argv[1]):
    i, name, kind, d = line.rstrip('\n').split('|')
    meta[int(i)] = (name, kind)
    reps[int(i)] += 1
    try:
        j = json.load(open(d + '/summary.json'))
    except (OSError, ValueError):
        continue
    a = j.get('accuracy') or {}
    runs[int(i)].append((j['time']['slam_cpu_ms_per_frame']['total'] / 1000.0,
                         a.get('ate_rmse_m', float('nan')), j['frames']['processed'],
                         j['frames']['in'], j['frames']['tracking_lost'], j['switches']))
rows = {}
for i, rs in runs.items():
    rows[i] = dict(cpu=min(r[0] for r in rs), ate=statistics.median(r[1] for r in rs),
                   kept=statistics.median(r[2] / r[3] for r in rs), lost=max(r[4] for r in rs),
                   switches=statistics.median(r[5] for r in rs))
default_cpu = rows[0]['cpu'] if 0 in rows else float('nan')
fixed = [i for i in rows if meta[i][1] == 'fixed']
singles = [i for i in rows if meta[i][1] == 'single']
def best(kinds, i):
    under = [rows[k]['ate'] for k in kinds if k != i and rows[k]['cpu'] <= 1.1 * rows[i]['cpu']]
    return min(under) if under else None
def cell(value, i):
    if value is None:
        return '—'
    if meta[i][1] == 'fixed':
        return f'{value:.4f}'
    return f"{value:.4f} ({'at or below' if rows[i]['ate'] <= value else 'above'})"
print(f'{sys.argv[2]}: {max(reps.values())} runs per row (SLAM CPU: the minimum; ATE: the median)\n')
print('| configuration | SLAM CPU s | % of default | kept | lost | switches | ATE m '
      '| best fixed at <= 1.1x CPU | best single at <= 1.1x CPU |')
print('|---|---|---|---|---|---|---|---|---|')
for i in sorted(rows):
    r = rows[i]
    single = cell(best(singles, i), i) if meta[i][1] == 'adaptive' else ''
    print(f"| {meta[i][0]} | {r['cpu']:.2f} | {100 * r['cpu'] / default_cpu:.1f} | "
          f"{100 * r['kept']:.0f} % | {r['lost']} | {r['switches']:g} | {r['ate']:.4f} | "
          f"{cell(best(fixed, i), i)} | {single} |")
PY
