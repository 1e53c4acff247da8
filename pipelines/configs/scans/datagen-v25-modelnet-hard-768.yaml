# v25 candidate (issue 14, session 34), new training pairs 1/2: the train split of the ModelNet40
# subset (127 shapes; the suite scores its test split) seen as v24's hard views, cameras 40 to 130
# degrees apart, overlap down to 20%, at the suite's 768 points per view. Since v11 every
# training set was of generated shapes, and v24's misses on the suite's ModelNet40 scans and low
# overlap are CAD shapes (flat boards, thin frames) the generators seldom make. The change: the
# shapes; the views, turn, learning rate and steps are v24's.
source:
  kind: modelnet_resampled
  path: ../shared/data/modelnet40_normal_resampled_subset
  split: train
protocols:
  virtual_scan: 0.9
  partial_noise: 0.1
pairs_per_shape: 12
shard_size: 128
seed: 6110
params:
  num_points: 768
  partial_points: 576
  view_angle_min: 40
  view_angle_max: 130
  min_overlap: 0.2
out: runs/scans/shards/v25-modelnet-hard-768
