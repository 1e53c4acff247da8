# The larger validation (issue 14, session 10), 1/2: 256 turned virtual-scan pairs of unseen
# generated shapes (seeds 5000..5255: no training, validation or suite seed), made because the
# 77- and 64-pair sets could not tell v9 from v10 (differences of 3 to 5 pairs either way).
source:
  kind: generated
  count: 256
  seed: 5000
  points: 16384
protocols:
  virtual_scan: 1.0
pairs_per_shape: 1
shard_size: 128
seed: 5001
params:
  num_points: 768
  turn_deg: 90
out: runs/scans/shards/val-large-scans
