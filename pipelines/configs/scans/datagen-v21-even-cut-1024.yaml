# v21 candidate (issue 14, session 30), new training pairs: 300 unseen organic shapes (seeds
# 46000..46299, in no other set) in v19's and v20's mix, with each virtual scan's returns spread
# evenly over what its camera sees (params.scan_density: even) instead of a scanner's density.
# The question: register() thins a dense real scan by a voxel grid before its 1,024-point subset,
# so the network sees real scans at an even density and was trained at a scanner's; on dense
# virtual scans v20 registers more pairs after the voxel grid than without it
# (benchmarks/subsample.py; docs/method.md, "Real inputs"). Does training at that density help?
source:
  kind: generated
  family: organic
  count: 300
  seed: 46000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 4610
params:
  num_points: 1024
  scan_density: even
out: runs/scans/shards/v21-even-cut-1024
