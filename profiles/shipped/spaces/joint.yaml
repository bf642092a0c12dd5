format: slamadapt-space/1
pipeline: kinfu
# The default space of `slamadapt make-profiles`: what trades SLAM time for accuracy, jointly with
# the runtime's budget gate at keep fractions 1, 1/2, 1/3 and 1/4. A fixed configuration at every
# frame is a point of it (keep_every 1), so the front is on or under every one it holds.
params:
  compute_size_ratio: {choices: [1, 2, 4]}
  volume_resolution: {choices: [64, 128, 256]}
  icp_iterations_l0: {min: 1, max: 10}
  icp_iterations_l1: {min: 1, max: 5}
  icp_iterations_l2: {min: 1, max: 4}
  integration_rate: {min: 1, max: 3}
  photometric: {choices: [true, false]}
  bilateral_filter: {choices: [true, false]}
fixed:
  threads: 1
keep_every: [1, 2, 3, 4]
gate: budget
