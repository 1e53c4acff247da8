# Shipped model v2, validation 1/2: unseen generated instances (seeds 900..), virtual scans and
# the low-overlap independent protocol at 768 points per cloud.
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
  partial_points: 576
out: runs/scans/shards/val-generated
