format: slamadapt-profiles/1
pipeline: "kinfu"
provenance:
  dataset: "synthetic:handheld?frames=90 (synthetic scene 'handheld' seed 1, 90 frames 320x240 at 30 Hz, noise on, 18 objects)"
  method: "slamadapt dse: sampler refine, budget 16 (shard 0/1), seed 1, drop rates keep_every [1, 2, 3, 4], objectives ate,energy (time = cpu time per frame), MS bound max of intensity_kl/depth_kl, energy modelled as CPU-seconds x 2 W"
  date: "2026-12-13T02:10:59Z"
  command: "slamadapt dse --space synthetic_space.yaml --source synthetic:handheld?frames=90 --budget 16 --sampler refine --seed 1 --objectives ate,energy --workers 2 --shard 0/1 --bound-statistic max --bound-intensity intensity_kl --cpu-power-w 2 --time-clock cpu --out syn_refine_e"
camera: {width: 320, height: 240, fx: 262.5, fy: 262.5, cx: 159.5, cy: 119.5}
divergence:
  intensity: "intensity_kl"
  depth: "depth_kl"
  statistic: "max"
objectives: ["ate_m", "energy_j_per_frame"]
profiles:
  - name: "dse11-k3"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
      icp_iterations_l1: 5
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 1
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 0.004116266571547733, depth: 0.014531095186253395}
    metrics:
      ate_m: 0.001835993157172666
      time_per_frame_ms: 16.633256099999844
      memory_mb: 3.17578125
      energy_j_per_frame: 0.01110824368888888
  - name: "dse13-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
      icp_iterations_l1: 4
      icp_iterations_l2: 3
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
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 0.0013793312137178049, depth: 0.012764125702664941}
    metrics:
      ate_m: 0.0009257082239797689
      time_per_frame_ms: 22.942088166666487
      memory_mb: 10.31640625
      energy_j_per_frame: 0.04597732762222222
  - name: "dse15-k2"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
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
      mu: 0.04
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 0.0025125555813154676, depth: 0.013699971593060134}
    metrics:
      ate_m: 0.001644471939245925
      time_per_frame_ms: 23.99828957777794
      memory_mb: 10.296875
      energy_j_per_frame: 0.02408624688888889
  - name: "dse10-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
      icp_iterations_l1: 5
      icp_iterations_l2: 3
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 1
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 0.0013793312137178049, depth: 0.012764125702664941}
    metrics:
      ate_m: 0.0006560334052760771
      time_per_frame_ms: 25.908151877777847
      memory_mb: 10.1171875
      energy_j_per_frame: 0.051927276511111134
  - name: "dse0-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
      icp_iterations_l1: 5
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 1
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 256
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 0.0013793312137178049, depth: 0.012764125702664941}
    metrics:
      ate_m: 0.000614077909307018
      time_per_frame_ms: 69.67156
      memory_mb: 66.17578125
      energy_j_per_frame: 0.14047856620000002
  - name: "dse3-k4"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
      icp_iterations_l1: 5
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 1
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.04
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 256
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 0.006889813601512085, depth: 0.01986896889899281}
    metrics:
      ate_m: 0.0014661986516122751
      time_per_frame_ms: 79.80426478260851
      memory_mb: 66.1484375
      energy_j_per_frame: 0.041784410866666656
