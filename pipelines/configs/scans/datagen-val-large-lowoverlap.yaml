# The larger validation (issue 14, session 10), 2/2: 256 low-overlap independent pairs of unseen
# generated shapes (seeds 6000..6255) at the suite's 1,024 points per cloud.
source:
  kind: generated
  count: 256
  seed: 6000
  points: 16384
protocols:
  low_overlap_independent: 1.0
pairs_per_shape: 1
shard_size: 128
seed: 6001
params:
  num_points: 1024
out: runs/scans/shards/val-large-lowoverlap
