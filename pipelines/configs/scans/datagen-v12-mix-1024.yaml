# Candidates v12 (issue 14, session 12), new training pairs: 500 unseen generated shapes (seed
# 12000; shape i of seed s is seeded s * 1,000,003 + i, so they are disjoint from every other
# training, validation and suite shape) at 1,024 points per cloud, the same mix as v11's fresh
# pairs: virtual scans and low overlap, which the shipped v11 still misses, and some
# partial + noise so that protocol is not forgotten.
source:
  kind: generated
  count: 500
  seed: 12000
  points: 16384
protocols:
  virtual_scan: 0.45
  low_overlap_independent: 0.45
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 710
params:
  num_points: 1024
out: runs/scans/shards/v12-mix-1024
