# Shipped model v4 (issue 14), training pairs 2/2: new views (pair seed 410) of the train split of
# the ModelNet40 subset at 768 points per view instead of 512.
source:
  kind: modelnet_resampled
  path: ../shared/data/modelnet40_normal_resampled_subset
  split: train
protocols:
  virtual_scan: 0.6
  partial_noise: 0.15
  low_overlap_independent: 0.25
pairs_per_shape: 24
shard_size: 128
seed: 410
params:
  num_points: 768
  partial_points: 576
out: runs/scans/shards/modelnet-768
