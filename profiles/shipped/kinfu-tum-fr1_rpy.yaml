format: slamadapt-profiles/1
pipeline: "kinfu"
provenance:
  dataset: "tum:/work/shared/data/tum_fr1_rpy (TUM RGB-D folder /work/shared/data/tum_fr1_rpy, 240 frames (240 colour, 240 depth listed), 640x480, ground truth for 240)"
  method: "slamadapt dse: sampler refine, budget 24 (shard 0/1), seed 1, drop rates keep_every [1, 2, 3, 4, 6, 8], objectives ate,energy (time = cpu time per frame), MS bound max of intensity_kl/depth_kl, energy modelled as CPU-seconds x 2 W"
  date: "2026-12-13T02:10:01Z"
  command: "slamadapt dse --space tum_space.yaml --source tum:/work/shared/data/tum_fr1_rpy --budget 24 --sampler refine --seed 1 --objectives ate,energy --workers 2 --shard 0/1 --bound-statistic max --bound-intensity intensity_kl --cpu-power-w 2 --time-clock cpu --out tum_refine_e"
divergence:
  intensity: "intensity_kl"
  depth: "depth_kl"
  statistic: "max"
objectives: ["ate_m", "energy_j_per_frame"]
profiles:
  - name: "dse20-k4"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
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
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 1.3512604545817126, depth: 0.2675091624977748}
    metrics:
      ate_m: 0.04091672997540843
      time_per_frame_ms: 10.68338396666467
      memory_mb: 3.27734375
      energy_j_per_frame: 0.005348607625000075
  - name: "dse22-k4"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 9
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
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 1.3512604545817126, depth: 0.2675091624977748}
    metrics:
      ate_m: 0.040883873526866246
      time_per_frame_ms: 12.154767783332924
      memory_mb: 3.28125
      energy_j_per_frame: 0.006086841066666556
  - name: "dse23-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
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
      mu: 0.024571678605201038
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 256
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03413647613156412}
    metrics:
      ate_m: 0.026300692834467336
      time_per_frame_ms: 31.168926966666486
      memory_mb: 66.1328125
      energy_j_per_frame: 0.06302497169166668
  - name: "dse14-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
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
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 256
      volume_shift: true
      volume_size: 4.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03413647613156412}
    metrics:
      ate_m: 0.025789944868211578
      time_per_frame_ms: 47.00578687083339
      memory_mb: 66.13671875
      energy_j_per_frame: 0.09431096010833334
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
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03413647613156412}
    metrics:
      ate_m: 0.024142592153477468
      time_per_frame_ms: 104.21775083749999
      memory_mb: 73.17578125
      energy_j_per_frame: 0.20929699969166665
