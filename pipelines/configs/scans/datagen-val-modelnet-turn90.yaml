# v8 validation (2/2 of the turned set): datagen-val-modelnet.yaml's pairs, each target then
# turned by up to 90 degrees about a random axis (params.turn_deg), as real scans differ by their
# view change as well as by the pose (docs/method.md, "The view change").
source:
  kind: modelnet_resampled
  path: ../shared/data/modelnet40_normal_resampled_subset
  split: test
protocols:
  virtual_scan: 1.0
pairs_per_shape: 1
shard_size: 48
seed: 902
params:
  num_points: 768
  turn_deg: 90
out: runs/scans/shards/val-modelnet-turn90
