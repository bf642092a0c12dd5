format: slamadapt-profiles/1
pipeline: [kinfu
