# Candidate v10 (issue 14), training pairs 3/4: the low-overlap independent protocol alone, at the
# suite's 1,024 points per cloud (each cut to 70% by its own plane), on new generated shapes
# (seeds 3000..3239, disjoint from the other training, validation and suite seeds). With the two
# 768-point sets it raises the low-overlap share of training from 25% to about 43%.
source:
  kind: generated
  count: 240
  seed: 3000
  points: 16384
protocols:
  low_overlap_independent: 1.0
pairs_per_shape: 8
shard_size: 128
seed: 510
params:
  num_points: 1024
out: runs/scans/shards/lowoverlap-1024
