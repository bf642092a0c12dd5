format: slamadapt-space/1
pipeline: kinfu
# The shipped fr1_rpy profiles (docs/dse.md "Bounds from windows"): the runtime's budget gate in
# the loop at keep fractions 1/2 and 1/3 (1/k), beside the SLAM parameters.
params:
  compute_size_ratio: {choices: [2, 4]}
  volume_resolution: {choices: [64, 128, 256]}
  icp_iterations_l0: {min: 1, max: 10}
  icp_iterations_l1: {min: 1, max: 5}
  icp_iterations_l2: {min: 1, max: 4}
  mu: {min: 0.02, max: 0.1, scale: log}
  integration_rate: {min: 1, max: 3}
  photometric: {choices: [true, false]}
fixed:
  threads: 1
keep_every: [2, 3]
# budget:photometric is what `gate: budget` meant when the shipped file was made (the runtime's
# default budget gate became budget:align@path later the same day; docs/results-gate.md).
gate: budget:photometric
