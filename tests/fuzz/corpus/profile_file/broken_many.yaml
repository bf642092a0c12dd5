format: slamadapt-profiles/9
pipeline: kinfu
colour: blue
provenance: {dataset: x, method: y}
objectives: [ate_m, ate_m, nonsense]
profiles:
  - name: a
    params: {icp_iterations: 2.5, voxel_size_m: 0.5, warp_drive: 9, mode: turbo}
    ms_bound: {intensity: -0.1, depth: .nan}
    metrics: {ate_m: 0.05, time_per_frame_ms: 0}
  - name: a
    params: [1, 2]
    ms_bound: {intensity: 0.1}
    metrics: {ate_m: fast, time_per_frame_ms: .inf}
  - 17
  - {name: [x], ms_bound: 3, metrics: {ate_m: 1, ate_m: 2}}
