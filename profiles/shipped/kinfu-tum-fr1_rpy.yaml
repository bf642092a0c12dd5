format: slamadapt-profiles/1
pipeline: "kinfu"
provenance:
  dataset: "tum:../shared/data/tum_fr1_rpy (TUM RGB-D folder ../shared/data/tum_fr1_rpy, 240 frames (240 colour, 240 depth listed), 640x480, ground truth for 240)"
  method: "slamadapt dse: sampler random, budget 32 (shard 0/1), seed 1, drop rates keep_every [2, 3], the runtime's gate budget (then budget:photometric; the space file now names it) at keep fraction 1/k, objectives ate,energy (time = cpu time per frame), MS bound from 1 s windows: the 0.9 quantile over the windows tracked (RPE <= 0.05 m and 5 deg, no loss) of the largest raw statistic at stride kept of intensity_kl/depth_kl, energy modelled as CPU-seconds x 2 W; run settings: the gate the profiles were measured with, switch cost energy (orders by energy per input frame), down_margin 0.8 and down_dwell_s 1 chosen afterwards on tum_fr1_rpy offline (docs/results-switching.md, section 4)"
  date: "2026-12-17T13:50:48Z"
  command: "slamadapt dse --space profiles/shipped/spaces/tum_fr1_rpy_gated.yaml --source tum:../shared/data/tum_fr1_rpy --budget 32 --sampler random --seed 1 --objectives ate,energy --workers 1 --shard 0/1 --bound-statistic window --bound-intensity intensity_kl --window-statistic raw --window-stride kept --bound-quantile 0.9 --window-target-m 0.05 --window-target-deg 5 --window-s 1 --cpu-power-w 2 --time-clock cpu --out /tmp/hb/tum_gated2"
camera: {width: 640, height: 480, fx: 525, fy: 525, cx: 319.5, cy: 239.5}
divergence:
  intensity: "intensity_kl"
  depth: "depth_kl"
  stride: "kept"
  statistic: "raw"
  bound: {window_s: 1.0, quantile: 0.9}
run: {gate: "budget:photometric", switch_cost: "energy", down_margin: 0.8, down_dwell_s: 1.0}
objectives: ["ate_m", "energy_j_per_frame"]
profiles:
  - name: "dse6-k3"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 3
      icp_iterations_l1: 1
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 2
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.024434283742803875
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 0.3333333333333333
    ms_bound: {intensity: 0.24220229912619384, depth: 0.04525853895114329}
    metrics:
      ate_m: 0.1302360092636345
      time_per_frame_ms: 9.131849487179485
      memory_mb: 18.3125
      energy_j_per_frame: 0.009042988383333277
  - name: "dse3-k2"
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
      integration_rate: 3
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.061548278639636037
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 0.5
    ms_bound: {intensity: 0.23498044180322086, depth: 0.03624363271207098}
    metrics:
      ate_m: 0.02928940780520766
      time_per_frame_ms: 13.90923385714286
      memory_mb: 18.1875
      energy_j_per_frame: 0.02183532517499997
  - name: "dse22-k3"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 7
      icp_iterations_l1: 4
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 3
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.03751990852454913
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 0.3333333333333333
    ms_bound: {intensity: 1.0983818006956314, depth: 0.12339026299705447}
    metrics:
      ate_m: 0.08190210625549683
      time_per_frame_ms: 15.042501884615385
      memory_mb: 17.9921875
      energy_j_per_frame: 0.014861047258333334
  - name: "dse19-k3"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 6
      icp_iterations_l1: 2
      icp_iterations_l2: 3
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 3
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.0857334455855324
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 0.3333333333333333
    ms_bound: {intensity: 0.24220229912619384, depth: 0.04525853895114329}
    metrics:
      ate_m: 0.050575321345685306
      time_per_frame_ms: 15.808762653846152
      memory_mb: 18.3203125
      energy_j_per_frame: 0.016079087699999897
  - name: "dse11-k3"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 8
      icp_iterations_l1: 2
      icp_iterations_l2: 4
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 1
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.026033789739737367
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 0.3333333333333333
    ms_bound: {intensity: 0.45758237505077926, depth: 0.06714075405671327}
    metrics:
      ate_m: 0.038952672014429306
      time_per_frame_ms: 16.246798846153844
      memory_mb: 21.3125
      energy_j_per_frame: 0.01842056139999997
  - name: "dse14-k2"
    params:
      bilateral_filter: true
      compute_size_ratio: 2
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 8
      icp_iterations_l1: 5
      icp_iterations_l2: 3
      icp_rgb_weight: 10.0
      icp_threshold: 1e-05
      integration_rate: 3
      lost_frames_before_restart: 5
      lost_inlier_ratio: 0.1
      max_pose_jump: 0.15
      max_pose_jump_deg: 20.0
      max_weight: 64
      mu: 0.028379435178167538
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 0.5
    ms_bound: {intensity: 0.23498044180322086, depth: 0.03624363271207098}
    metrics:
      ate_m: 0.026315052472071682
      time_per_frame_ms: 76.58939834453781
      memory_mb: 27.97265625
      energy_j_per_frame: 0.10146824014166664
