# Shipped model v2, validation 2/2: virtual scans of the ModelNet40 subset's test split.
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
out: runs/scans/shards/val-modelnet
