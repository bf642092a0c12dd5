format: slamadapt-profiles/1
pipeline: "kinfu"
provenance:
  dataset: "tum:.../tum_fr1_rpy (TUM RGB-D folder .../tum_fr1_rpy, 240 frames (240 colour, 240 depth listed), 640x480, ground truth for 240)"
  method: "slamadapt dse: sampler refine, budget 32 (shard 0/1), seed 1, drop rates keep_every [1, 2, 3, 4], the runtime's gate budget at keep fraction 1/k, objectives ate,time (time = cpu time per frame), MS bound from 1 s windows: the 0.9 quantile over the windows tracked (RPE <= 0.05 m and 5 deg, no loss) of the largest raw statistic at stride kept of intensity_kl/depth_kl, energy modelled as CPU-seconds x 2 W (no RAPL: .../powercap: no such folder (no powercap driver)); errors against the pipeline's defaults at every frame (--reference auto; OUT/reference/)"
  date: "2026-12-25T11:43:27Z"
  command: "slamadapt dse --space .../joint.yaml --source tum:.../tum_fr1_rpy --budget 32 --sampler refine --seed 1 --objectives ate,time --workers 2 --shard 0/1 --reference auto --bound-statistic window --bound-intensity intensity_kl --window-statistic raw --window-stride kept --bound-quantile 0.9 --window-target-m 0.05 --window-target-deg 5 --window-s 1 --cpu-power-w 2 --time-clock cpu --out .../mp-a"
  energy_source: "modelled"
camera: {width: 640, height: 480, fx: 525.0, fy: 525.0, cx: 319.5, cy: 239.5}
difficulty: {frames: 240, intensity: {p50: 0.011617902283165726, p95: 0.18726380543500895, max: 1.2684551548943181}, depth: {p50: 0.0073185653565635, p95: 0.01847511031438262, max: 0.03413647613156412}}
divergence:
  intensity: "intensity_kl"
  depth: "depth_kl"
  stride: "kept"
  statistic: "raw"
  bound: {window_s: 1.0, quantile: 0.9}
run: {gate: "budget", switch_cost: "time"}
objectives: ["ate_m", "time_per_frame_ms"]
profiles:
  - name: "dse29-k4"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 3
      icp_iterations_l1: 1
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
      volume_resolution: 64
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 0.25
    ms_bound: {intensity: 0.6698069756949563, depth: 0.11747090164834662}
    metrics:
      ate_m: 0.11188179072870916
      time_per_frame_ms: 7.303137749999997
      memory_mb: 18.71875
      energy_j_per_frame: 0.00660328042499998
  - name: "dse22-k4"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 2
      icp_iterations_l1: 1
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
    keep_fraction: 0.25
    ms_bound: {intensity: 0.6698069756949563, depth: 0.098838217304837}
    metrics:
      ate_m: 0.060275534270800374
      time_per_frame_ms: 7.6723713750000035
      memory_mb: 18.62890625
      energy_j_per_frame: 0.006584573758333315
  - name: "dse6-k4"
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
    keep_fraction: 0.25
    ms_bound: {intensity: 0.8436368256430118, depth: 0.15806417635830572}
    metrics:
      ate_m: 0.05218266072463358
      time_per_frame_ms: 7.924231928571428
      memory_mb: 21.359375
      energy_j_per_frame: 0.007178857483333386
  - name: "dse24-k1"
    params:
      bilateral_filter: false
      compute_size_ratio: 4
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
      mu: 0.04
      photometric: false
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 1.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03413647613156412}
    metrics:
      ate_m: 0.04472901575205155
      time_per_frame_ms: 10.669921548387082
      memory_mb: 28.82421875
      energy_j_per_frame: 0.027959454650000028
  - name: "dse16-k1"
    params:
      bilateral_filter: false
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
      icp_iterations_l1: 5
      icp_iterations_l2: 3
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
      volume_resolution: 128
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 1.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03413647613156412}
    metrics:
      ate_m: 0.044078579228822135
      time_per_frame_ms: 11.280289013824884
      memory_mb: 19.89453125
      energy_j_per_frame: 0.029399022291666674
  - name: "dse25-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 10
      icp_iterations_l1: 5
      icp_iterations_l2: 2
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
      volume_resolution: 128
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 1.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03413647613156412}
    metrics:
      ate_m: 0.04126751856780131
      time_per_frame_ms: 12.603966709677412
      memory_mb: 19.07421875
      energy_j_per_frame: 0.032190940150000104
  - name: "dse26-k1"
    params:
      bilateral_filter: true
      compute_size_ratio: 4
      degraded_inlier_ratio: 0.3
      depth_cutoff: 4.0
      icp_distance_threshold: 0.1
      icp_iterations_l0: 9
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
      mu: 0.04
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 128
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 1.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03697514434905402}
    metrics:
      ate_m: 0.01590938681046422
      time_per_frame_ms: 15.202784511520738
      memory_mb: 19.89453125
      energy_j_per_frame: 0.039332280299999904
  - name: "dse19-k1"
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
      integration_rate: 2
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
    keep_fraction: 1.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03697514434905402}
    metrics:
      ate_m: 0.005683461669414765
      time_per_frame_ms: 26.36608004587156
      memory_mb: 82.734375
      energy_j_per_frame: 0.0676441241500001
  - name: "dse13-k1"
    params:
      bilateral_filter: false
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
      photometric: true
      threads: 1
      tracking_rate: 1
      volume_resolution: 256
      volume_shift: true
      volume_size: 4.0
    keep_fraction: 1.0
    ms_bound: {intensity: 1.2684551548943181, depth: 0.03697514434905402}
    metrics:
      ate_m: 0.0052261453518026866
      time_per_frame_ms: 81.79103436697247
      memory_mb: 91.30859375
      energy_j_per_frame: 0.20383331979166666
