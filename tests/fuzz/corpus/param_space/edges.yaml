format: slamadapt-space/1
params:
  mu: {min: 0.000000001, max: 0.5, scale: log}
  max_weight: {min: 1, max: 1}
keep_every: [1000000]
