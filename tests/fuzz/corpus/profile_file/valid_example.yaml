# EXAMPLE ONLY: invented numbers for parser tests and fuzz seeds, not measurements.
format: slamadapt-profiles/1
pipeline: kinfu
provenance:
  dataset: example (not measured)
  method: hand-written example
  date: 2026-12-12
  command: none
divergence: {intensity: kl, depth: kl, statistic: p95}
objectives: [ate_m, time_per_frame_ms]
profiles:
  - name: fast
    params: {icp_iterations: 4, voxel_size_m: 0.02, mode: fast}
    ms_bound: {intensity: 0.2, depth: 0.15}
    metrics: {ate_m: 0.05, time_per_frame_ms: 12.5, memory_mb: 300, energy_j_per_frame: 0.1}
  - name: robust
    params:
      icp_iterations: 10
      voxel_size_m: 0.01
      mode: accurate
    ms_bound: {intensity: 0.8, depth: 0.6}
    metrics: {ate_m: 0.03, time_per_frame_ms: 40}
