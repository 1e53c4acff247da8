# Validation of organic shapes (issue 14, session 18), 2/2: 256 low-overlap pairs with
# independent samples of unseen organic generated shapes (seeds 16000..16255), as
# datagen-val-large-lowoverlap.yaml draws them of primitive shapes.
source:
  kind: generated
  family: organic
  count: 256
  seed: 16000
  points: 16384
protocols:
  low_overlap_independent: 1.0
pairs_per_shape: 1
shard_size: 128
seed: 16001
params:
  num_points: 1024
out: runs/scans/shards/val-organic-lowoverlap
