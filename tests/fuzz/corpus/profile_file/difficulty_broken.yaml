format: slamadapt-profiles/1
pipeline: kinfu
provenance:
  dataset: example
  method: hand-written example for tests
  date: 2026-12-12
  command: none
difficulty: {frames: 2.5, intensity: {p50: 0.5, p95: 0.4, max: .inf}, depth: [1, 2]}
divergence: {intensity: kl, depth: kl, statistic: p95}
objectives: [ate_m, time_per_frame_ms]
profiles:
  - name: fast
    params: {icp_iterations: 4, voxel_size_m: 0.02, integrate: true, mode: fast}
    ms_bound: {intensity: 0.2, depth: 0.15}
    metrics: {ate_m: 0.05, time_per_frame_ms: 12.5, memory_mb: 300, energy_j_per_frame: 0.1}
  - name: robust
    params:
      icp_iterations: 10
      voxel_size_m: 0.01
      pyramid_levels: 4
    ms_bound: {intensity: 0.8, depth: 0.6}
    metrics: {ate_m: 0.03, time_per_frame_ms: 40}
