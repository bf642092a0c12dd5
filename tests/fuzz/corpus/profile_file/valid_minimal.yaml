# EXAMPLE ONLY: invented numbers.
format: slamadapt-profiles/1
pipeline: kinfu
provenance: {dataset: x, method: y, date: z}
objectives: [ate_m]
profiles:
  - name: only
    ms_bound: {intensity: 1, depth: 1}
    metrics: {ate_m: 0.1, time_per_frame_ms: 5, gpu_w: 2}
