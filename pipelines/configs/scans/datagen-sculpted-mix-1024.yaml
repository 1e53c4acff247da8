# Candidate v15 (issue 14, session 19), new training pairs: 400 sculpted generated shapes
# (source.family: sculpted, datagen/shapes.py: organic bodies with flat faces, thin rods and, in
# half the categories, a handle; seed 18000, in no other set) at 1,024 points per cloud, the mix
# of v11's, v12's and the organic pairs: virtual scans and low overlap, with some partial + noise
# so that protocol is not forgotten.
source:
  kind: generated
  family: sculpted
  count: 400
  seed: 18000
  points: 16384
protocols:
  virtual_scan: 0.45
  low_overlap_independent: 0.45
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 1810
params:
  num_points: 1024
out: runs/scans/shards/sculpted-mix-1024
