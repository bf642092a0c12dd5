format: slamadapt-profiles/1
pipeline: "kinfu"
provenance:
  dataset: "tum:/work/shared/data/tum_fr1_rpy (TUM RGB-D folder /work/shared/data/tum_fr1_rpy, 240 frames (240 colour, 240 depth listed), 640x480, ground truth for 240, first 90 frames)"
  method: "slamadapt dse: sampler refine, budget 20 (shard 0/1), seed 1, drop rates keep_every [1, 2, 3, 4, 6, 8], objectives ate,time (time = cpu time per frame), MS bound max of intensity_kl/depth_kl, energy modelled as CPU-seconds x 2 W"
  date: "2026-12-12T23:53:18Z"
  command: "slamadapt dse --space tum_space.yaml --source tum:/work/shared/data/tum_fr1_rpy --budget 20 --sampler refine --seed 1 --objectives ate,time --workers 1 --shard 0/1 --max-frames 90 --bound-statistic max --bound-intensity intensity_kl --cpu-power-w 2 --time-clock cpu --out tum_refine"
divergence:
  intensity: "intensity_kl"
  depth: "depth_kl"
  statistic: "max"
objectives: ["ate_m", "time_per_frame_ms"]
profiles:
  - name: "dse15-k2"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 9
      icp_iterations_l1: 3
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
      volume_resolution: 256
      volume_size: 4.0
    ms_bound: {intensity: 0.6552249773294072, depth: 0.07573486019174913}
    metrics:
      ate_m: 0.08200046464396185
      time_per_frame_ms: 57.54603402222134
      memory_mb: 63.91015625
      energy_j_per_frame: 0.05850106042222226
  - name: "dse14-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 9
      icp_iterations_l1: 3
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
      volume_resolution: 256
      volume_size: 4.0
    ms_bound: {intensity: 1.232169493919308, depth: 0.02991507651723868}
    metrics:
      ate_m: 0.057397040981567775
      time_per_frame_ms: 64.36362082222169
      memory_mb: 63.91015625
      energy_j_per_frame: 0.12959049520000007
