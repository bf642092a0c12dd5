format: slamadapt-profiles/1
pipeline: "kinfu"
provenance:
  dataset: "synthetic:handheld?frames=90 (synthetic scene 'handheld' seed 1, 90 frames 320x240 at 30 Hz, noise on, 18 objects)"
  method: "slamadapt dse: sampler refine, budget 16 (shard 0/1), seed 1, drop rates keep_every [1, 2, 3, 4], objectives ate,time (time = cpu time per frame), MS bound max of intensity_kl/depth_kl, energy modelled as CPU-seconds x 2 W"
  date: "2026-12-12T23:52:23Z"
  command: "slamadapt dse --space synthetic_space.yaml --source synthetic:handheld?frames=90 --budget 16 --sampler refine --seed 1 --objectives ate,time --workers 1 --shard 0/1 --bound-statistic max --bound-intensity intensity_kl --cpu-power-w 2 --time-clock cpu --out syn_refine"
divergence:
  intensity: "intensity_kl"
  depth: "depth_kl"
  statistic: "max"
objectives: ["ate_m", "time_per_frame_ms"]
profiles:
  - name: "dse9-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 8
      icp_iterations_l1: 4
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 2
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 64
      volume_size: 4.0
    ms_bound: {intensity: 0.0013793312137178049, depth: 0.012764125702664941}
    metrics:
      ate_m: 0.0031228844327304568
      time_per_frame_ms: 21.428504322221883
      memory_mb: 2.62109375
      energy_j_per_frame: 0.042907661155555527
  - name: "dse12-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 9
      icp_iterations_l1: 4
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 2
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04408411904954987
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_size: 4.0
    ms_bound: {intensity: 0.0013793312137178049, depth: 0.012764125702664941}
    metrics:
      ate_m: 0.0012372124764800747
      time_per_frame_ms: 28.850472166667064
      memory_mb: 0.0
      energy_j_per_frame: 0.05777030833333344
  - name: "dse11-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 9
      icp_iterations_l1: 4
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 1
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04408411904954987
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_size: 4.0
    ms_bound: {intensity: 0.0013793312137178049, depth: 0.012764125702664941}
    metrics:
      ate_m: 0.0009571707594390729
      time_per_frame_ms: 54.749675555555186
      memory_mb: 8.0
      energy_j_per_frame: 0.10962716257777774
  - name: "dse10-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 9
      icp_iterations_l1: 5
      icp_iterations_l2: 2
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 1
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_size: 4.0
    ms_bound: {intensity: 0.0013793312137178049, depth: 0.012764125702664941}
    metrics:
      ate_m: 0.0008829833868564886
      time_per_frame_ms: 77.998992622223
      memory_mb: 9.40625
      energy_j_per_frame: 0.1561673138666666
