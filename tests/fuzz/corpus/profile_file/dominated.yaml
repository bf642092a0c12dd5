# EXAMPLE ONLY: a front with a dominated point (warning).
format: slamadapt-profiles/1
pipeline: kinfu
provenance: {dataset: x, method: y, date: z}
objectives: [ate_m, time_per_frame_ms]
profiles:
  - {name: a, ms_bound: {intensity: 0.5, depth: 0.5}, metrics: {ate_m: 0.05, time_per_frame_ms: 10}}
  - {name: b, ms_bound: {intensity: 0.4, depth: 0.5}, metrics: {ate_m: 0.06, time_per_frame_ms: 11}}
  - {name: c, ms_bound: {intensity: 0.5, depth: 0.5}, metrics: {ate_m: 0.05, time_per_frame_ms: 10}}
