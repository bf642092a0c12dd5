format: slamadapt-space/1
params:
  mu: {min: 0.01, max: 0.1, scale: log}
  compute_size_ratio: {min: 1, max: 8}
  photometric: {choices: [true, false]}
