format: slamadapt-space/1
pipeline: orbslam
params:
  nope: {min: 1, max: 2}
  mu: {min: 0.3, max: 0.1}
  volume_resolution: {choices: []}
  compute_size_ratio: {choices: [3]}
  photometric: {min: 0, max: 1}
  icp_iterations_l0: {min: 2.5, max: x}
fixed:
  threads: many
  mu: 0.1
keep_every: [0, 1, 1]
colour: yes
