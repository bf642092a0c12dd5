#!/usr/bin/env bash
# Soak test: `slamadapt run` for a given time on a looping source played in real time at three
# times the rate the SLAM pipeline sustains, with DDS on (loopback-only Cyclone config, explicit
# domain), --out writing every file.
#
# The source is `loop:synthetic:handheld?frames=90` (90 rendered frames cached once, then played
# forward and back: a frame costs a copy, so the source keeps its rate on a loaded machine, which
# the renderer did not). The SLAM rate is measured first (`--speed auto`, the default): 300 frames
# of the same source with the same settings, as fast as SLAM takes them; the speed is then
# RATE_FACTOR (3) x that rate / the source's 30 Hz. Every PERIOD seconds it records the process's
# resident set size, open file descriptors, threads, and the decision / pose latency percentiles
# of the frames of the last period (from frames.csv) into a CSV. At the end: the first and last
# rows, the RSS and fd growth, and the run's summary.
#
#   scripts/soak.sh [--duration S] [--period S] [--speed X|auto] [--rate-factor F] [--source SRC]
#                   [--out DIR] [--binary PATH] [--dds-domain N]
#        defaults:  3600 s, 10 s, auto, 3, loop:synthetic:handheld?frames=90, soak-out, build/ci, 169
#   nice -n 10 scripts/soak.sh --duration 3600
#
# Output: DIR/soak.csv (columns below), DIR/calibration.txt, DIR/run/ (the run's own files),
# DIR/stdout.txt, stderr.txt.
set -euo pipefail

duration=3600
period=10
speed=auto
rate_factor=3
source='loop:synthetic:handheld?frames=90'
out=soak-out
here="$(cd "$(dirname "$0")/.." && pwd)"
binary="$here/build/ci/runtime/slamadapt"
domain=169

while [[ $# -gt 0 ]]; do
  case "$1" in
    --duration) duration="$2"; shift 2 ;;
    --period) period="$2"; shift 2 ;;
    --speed) speed="$2"; shift 2 ;;
    --rate-factor) rate_factor="$2"; shift 2 ;;
    --source) source="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --binary) binary="$2"; shift 2 ;;
    --dds-domain) domain="$2"; shift 2 ;;
    -h|--help) sed -n '2,21p' "$0"; exit 0 ;;
    *) echo "soak.sh: unknown argument '$1' (see --help)" >&2; exit 2 ;;
  esac
done
[[ -x "$binary" ]] || { echo "soak.sh: no program at $binary (build the slamadapt target, or --binary)" >&2; exit 2; }

mkdir -p "$out"
rm -rf "$out/run"
csv="$out/soak.csv"
slam_args=(--gate every --set volume_resolution=64 --set compute_size_ratio=4)

if [[ "$speed" == auto ]]; then
  # The SLAM rate on this machine now: the same source and settings, as fast as SLAM takes them.
  rm -rf "$out/calibration"
  "$binary" run --source "$source" --max-frames 300 "${slam_args[@]}" --quiet --no-plot \
    --out "$out/calibration" >/dev/null 2>"$out/calibration.stderr.txt"
  speed=$(python3 -c "
import json; s = json.load(open('$out/calibration/summary.json'))
ms = s['time']['slam_ms_per_frame']['mean']
print('%.2f' % ($rate_factor * 1000.0 / ms / 30.0))")
  python3 -c "
import json; s = json.load(open('$out/calibration/summary.json'))
ms = s['time']['slam_ms_per_frame']['mean']
print('calibration: 300 frames as fast as consumed, SLAM %.1f ms/frame = %.1f frames/s; speed %s x 30 Hz = %.0f frames/s (%s x the SLAM rate)' % (ms, 1000 / ms, '$speed', 30 * $speed, '$rate_factor'))" | tee "$out/calibration.txt"
fi

"$binary" run --source "$source" --realtime --speed "$speed" "${slam_args[@]}" \
  --dds-domain "$domain" --dds-ns soak --dds-config "$here/tests/support/dds_loopback.xml" --quiet --no-plot --out "$out/run" \
  >"$out/stdout.txt" 2>"$out/stderr.txt" &
pid=$!
trap 'kill -INT $pid 2>/dev/null || true' EXIT

echo "elapsed_s,rss_kb,open_fds,threads,rows,rows_per_s,decision_latency_p50_ms,decision_latency_p99_ms,pose_latency_p50_ms,pose_latency_p99_ms,slam_queue_drops,slam_processed" >"$csv"
start=$(date +%s)
last_rows=0
last_t=$start
while kill -0 "$pid" 2>/dev/null; do
  sleep "$period"
  now=$(date +%s)
  elapsed=$((now - start))
  [[ -r /proc/$pid/status ]] || break
  rss=$(awk '/^VmRSS:/ { print $2 }' "/proc/$pid/status")
  threads=$(awk '/^Threads:/ { print $2 }' "/proc/$pid/status")
  fds=$(ls "/proc/$pid/fd" 2>/dev/null | wc -l)
  # frames.csv appears once the source is open (the loop renders its frames first).
  [[ -r "$out/run/frames.csv" ]] || { echo "soak.sh: $elapsed s: no frames.csv yet" >&2; continue; }
  rows=$(($(wc -l <"$out/run/frames.csv") - 1))
  new=$((rows - last_rows))
  # Latencies of the rows written in this period (columns decision_latency_ms = 15, reason = 12,
  # pose_latency_ms = 19 of frames.csv; see runtime/core/outputs.hpp).
  stats=$(tail -n "$((new > 0 ? new : 1))" "$out/run/frames.csv" | awk -F, '
    function pct(a, n, p,   i, j, t) {  # insertion sort is fine for one period of rows
      for (i = 2; i <= n; i++) { t = a[i]; for (j = i - 1; j >= 1 && a[j] > t; j--) a[j + 1] = a[j]; a[j + 1] = t }
      return n ? a[int((n - 1) * p) + 1] : ""
    }
    $1 ~ /^[0-9]+$/ {
      if ($15 != "") d[++nd] = $15
      if ($19 != "") q[++nq] = $19
      if ($12 == "slam_queue_full") drops++
    }
    END { printf "%s,%s,%s,%s,%d,%d", pct(d, nd, 0.5), pct(d, nd, 0.99), pct(q, nq, 0.5), pct(q, nq, 0.99), drops, nq }')
  echo "$elapsed,$rss,$fds,$threads,$rows,$(awk -v n="$new" -v p="$((now - last_t))" 'BEGIN { printf "%.1f", (p > 0 ? n / p : 0) }'),$stats" >>"$csv"
  last_rows=$rows
  last_t=$now
  if ((elapsed >= duration)); then break; fi
done

trap - EXIT
kill -INT "$pid" 2>/dev/null || true
status=0
wait "$pid" || status=$?
echo "soak.sh: slamadapt exited with $status after $(( $(date +%s) - start )) s; samples in $csv"
awk -F, 'NR == 2 { r0 = $2; f0 = $3; print "  first sample: " $0 } END { print "  last sample:  " $0;
  printf "  RSS %d -> %d kB (%+d kB), open fds %d -> %d\n", r0, $2, $2 - r0, f0, $3 }' "$csv"
[[ -f "$out/run/summary.json" ]] && python3 -c "
import json,sys; s=json.load(open('$out/run/summary.json'))
f=s['frames']; t=s['time']
print('  frames in %d, processed %d, dropped %s' % (f['in'], f['processed'], f['dropped']))
print('  decision latency p50 %.3f p99 %.3f ms; pose latency p50 %.1f p99 %.1f ms; SLAM %.1f ms/frame' % (
  t['decision_latency_ms']['p50'], t['decision_latency_ms']['p99'], t['pose_latency_ms']['p50'],
  t['pose_latency_ms']['p99'], t['slam_ms_per_frame']['mean']))"
exit "$status"
