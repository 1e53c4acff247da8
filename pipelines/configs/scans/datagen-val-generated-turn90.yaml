# v8 validation (1/2 of the turned set): datagen-val-generated.yaml's pairs, each target then
# turned by up to 90 degrees about a random axis (params.turn_deg), as real scans differ by their
# view change as well as by the pose (docs/method.md, "The view change").
source:
  kind: generated
  count: 48
  seed: 900
  points: 16384
protocols:
  virtual_scan: 0.5
  low_overlap_independent: 0.25
  partial_noise: 0.25
pairs_per_shape: 1
shard_size: 48
seed: 901
params:
  num_points: 768
  turn_deg: 90
  partial_points: 576
out: runs/scans/shards/val-generated-turn90
