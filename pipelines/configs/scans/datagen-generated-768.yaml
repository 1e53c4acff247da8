# Shipped model v4 (issue 14), training pairs 1/2: new generated shapes (seeds 2000..2639,
# disjoint from v2/v3's 100..579, validation's 900.. and the suite's 7..38) with virtual scans of
# 768 points per view instead of 512, the size the suite registers (points per cloud, item 3).
source:
  kind: generated
  count: 640
  seed: 2000
  points: 16384
protocols:
  virtual_scan: 0.6
  partial_noise: 0.15
  low_overlap_independent: 0.25
pairs_per_shape: 10
shard_size: 128
seed: 310
params:
  num_points: 768
  partial_points: 576
out: runs/scans/shards/generated-768
