# Candidate v11 (issue 14, session 11), new training pairs: unseen generated shapes (seeds
# 4000..4399, disjoint from every other training, validation and suite seed) at 1,024 points per
# cloud, weighted to the two protocols the shipped v10 still misses (virtual scans 0.50 and low
# overlap 0.43 on the suite), with some partial + noise so that protocol is not forgotten.
source:
  kind: generated
  count: 400
  seed: 4000
  points: 16384
protocols:
  virtual_scan: 0.45
  low_overlap_independent: 0.45
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 610
params:
  num_points: 1024
out: runs/scans/shards/v11-mix-1024
