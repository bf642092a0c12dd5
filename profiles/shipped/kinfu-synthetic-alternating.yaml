format: slamadapt-profiles/1
pipeline: "kinfu"
provenance:
  dataset: "synthetic:alternating?frames=600 (synthetic scene 'alternating' seed 1, 600 frames 320x240 at 30 Hz, noise on: slow on [6k, 6k+4) s, 5x faster on [6k+4, 6k+6) s); light's ATE on synthetic:handheld?frames=300 (the same scene and path at the slow speed)"
  method: "measured, not a DSE front: each profile run alone by slamadapt run (--profiles none --set PARAMS, budget gate budget:align at keep fraction 0.5, switcher statistic = 0.75 quantile of the last 5 kept frames' align flow / depth_kl); bound = max of that statistic over the frames where the profile tracked: light over the slow stretches from 0.5 s after each starts (197 kept frames, none lost; it loses track in the first fast stretch), robust over every frame more than 1 s from a lost one (284 of 311); ate_m = RMSE ATE of that run (light: synthetic:handheld?frames=300, never lost; robust: the whole alternating stream, 5 frames lost in the first fast stretch); time_per_frame_ms = mean SLAM wall time per processed frame on a shared 2-core machine under load (~7); energy modelled as time_per_frame x 2 W"
  date: "2026-12-17"
  command: "slamadapt run --source SRC --profiles none --set compute_size_ratio=4 --set icp_iterations_l0=2 --set icp_iterations_l1=2 --set icp_iterations_l2=2 --set photometric=false --set volume_resolution=128 --set threads=1 --gate budget:align --intensity-measure align --out DIR (light; robust: compute_size_ratio=2, icp 10/5/4, photometric=true); bounds from DIR/frames.csv (docs/runtime.md, 'The default run')"
  energy_source: "modelled"
camera: {width: 320, height: 240, fx: 262.5, fy: 262.5, cx: 159.5, cy: 119.5}
divergence:
  intensity: "align"
  depth: "depth_kl"
  statistic: "max"
objectives: ["ate_m", "time_per_frame_ms"]
profiles:
  - name: "light"
    params:
      compute_size_ratio: 4
      icp_iterations_l0: 2
      icp_iterations_l1: 2
      icp_iterations_l2: 2
      photometric: false
      volume_resolution: 128
      threads: 1
    ms_bound: {intensity: 14.67, depth: 0.01607}
    metrics:
      ate_m: 0.0070
      time_per_frame_ms: 81.4
      energy_j_per_frame: 0.1628
  - name: "robust"
    params:
      compute_size_ratio: 2
      icp_iterations_l0: 10
      icp_iterations_l1: 5
      icp_iterations_l2: 4
      photometric: true
      volume_resolution: 128
      threads: 1
    ms_bound: {intensity: 23.2, depth: 0.02965}
    metrics:
      ate_m: 0.2636
      time_per_frame_ms: 161.7
      energy_j_per_frame: 0.3234
