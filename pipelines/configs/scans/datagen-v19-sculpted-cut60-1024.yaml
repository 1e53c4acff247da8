# Candidate v19 (issue 14, session 26), new training pairs 2/2: 300 sculpted generated shapes
# (seeds 28000..28299, in no other set) at 1,024 points per cloud, the mix of
# datagen-v19-organic-cut-1024.yaml with harder cuts: each plane keeps 60% of a cloud (keep_ratio
# 0.6, against 0.7 everywhere else), so that the model sees less overlap than it is validated on.
source:
  kind: generated
  family: sculpted
  count: 300
  seed: 28000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 2810
params:
  num_points: 1024
  keep_ratio: 0.6
out: runs/scans/shards/v19-sculpted-cut60-1024
