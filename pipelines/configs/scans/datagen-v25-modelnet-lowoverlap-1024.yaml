# v25 candidate (issue 14, session 34), new training pairs 2/2: the low-overlap independent
# protocol (two disjoint samples, each cut by its own plane to 70%, noise) on the train split of
# the ModelNet40 subset at the suite's 1,024 points per cloud, new pair seed 6210 (v10, in v24's
# lineage, trained on the same shapes' seed-610 pairs: datagen-modelnet-lowoverlap-1024.yaml).
source:
  kind: modelnet_resampled
  path: ../shared/data/modelnet40_normal_resampled_subset
  split: train
protocols:
  low_overlap_independent: 1.0
pairs_per_shape: 12
shard_size: 128
seed: 6210
params:
  num_points: 1024
out: runs/scans/shards/v25-modelnet-lowoverlap-1024
