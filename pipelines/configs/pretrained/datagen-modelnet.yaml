# Pretrained model (issue 8), training pairs 2/2: the train split of a ModelNet40 folder in the
# modelnet40_normal_resampled layout (10,000 points per shape, so independent samples exist).
source:
  kind: modelnet_resampled
  path: ../shared/data/modelnet40_normal_resampled_subset
  split: train
protocols:
  partial_noise: 0.4
  independent: 0.2
  low_overlap_independent: 0.4
pairs_per_shape: 24
shard_size: 128
seed: 200
params:
  num_points: 512
  partial_points: 384
out: runs/pretrained/shards/modelnet
