# Candidate v10 (issue 14), training pairs 4/4: the low-overlap independent protocol alone on the
# train split of the ModelNet40 subset, new pair seed 610, 1,024 points per cloud.
source:
  kind: modelnet_resampled
  path: ../shared/data/modelnet40_normal_resampled_subset
  split: train
protocols:
  low_overlap_independent: 1.0
pairs_per_shape: 8
shard_size: 128
seed: 610
params:
  num_points: 1024
out: runs/scans/shards/modelnet-lowoverlap-1024
