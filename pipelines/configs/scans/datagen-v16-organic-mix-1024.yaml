# Candidate v16 (issue 14, session 21), fresh training pairs, 1/3 of each family: 200 unseen
# organic shapes (source.family: organic; seed 21000, in no other set: shape i of seed s is seeded
# s * 1,000,003 + i) at 1,024 points per cloud, v15's protocol mix.
source:
  kind: generated
  family: organic
  count: 200
  seed: 21000
  points: 16384
protocols:
  virtual_scan: 0.45
  low_overlap_independent: 0.45
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 2110
params:
  num_points: 1024
out: runs/scans/shards/v16-organic-mix-1024
