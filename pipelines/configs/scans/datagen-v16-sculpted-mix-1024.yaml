# Candidate v16 (issue 14, session 21), fresh training pairs, 1/3 of each family: 200 unseen
# sculpted shapes (source.family: sculpted; seed 22000, in no other set: shape i of seed s is seeded
# s * 1,000,003 + i) at 1,024 points per cloud, v15's protocol mix.
source:
  kind: generated
  family: sculpted
  count: 200
  seed: 22000
  points: 16384
protocols:
  virtual_scan: 0.45
  low_overlap_independent: 0.45
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 2210
params:
  num_points: 1024
out: runs/scans/shards/v16-sculpted-mix-1024
