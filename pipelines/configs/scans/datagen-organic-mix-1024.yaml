# Candidate v14 (issue 14, session 18), new training pairs: 400 organic generated shapes
# (source.family: organic, datagen/shapes.py: ellipsoids with lobes and bumps at three scales,
# detailed and asymmetric, as scanned statues and animals are; seed 14000, in no other set) at
# 1,024 points per cloud, v11's and v12's mix: virtual scans and low overlap, with some
# partial + noise so that protocol is not forgotten.
source:
  kind: generated
  family: organic
  count: 400
  seed: 14000
  points: 16384
protocols:
  virtual_scan: 0.45
  low_overlap_independent: 0.45
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 1410
params:
  num_points: 1024
out: runs/scans/shards/organic-mix-1024
