format: slamadapt-space/1
pipeline: kinfu
fixed:
  threads: 1
keep_every: [1]
