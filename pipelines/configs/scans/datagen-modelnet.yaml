# Shipped model v2 (issue 14), training pairs 2/2: the train split of a ModelNet40 folder in the
# modelnet40_normal_resampled layout (10,000 points per shape).
source:
  kind: modelnet_resampled
  path: ../shared/data/modelnet40_normal_resampled_subset
  split: train
protocols:
  virtual_scan: 0.6
  partial_noise: 0.15
  low_overlap_independent: 0.25
pairs_per_shape: 32
shard_size: 128
seed: 400
params:
  num_points: 512
  partial_points: 384
out: runs/scans/shards/modelnet
