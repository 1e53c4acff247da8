# v27 candidate (issue 14, session 36), new training pairs: 300 unseen primitives shapes
# (seeds 56000..56299, in no other set) seen from cameras 60 to 140 degrees apart (40 to 130
# in v24's hard views, 20 to 120 before), pairs sharing down to 15% of the surface (20% in v24),
# and whole views 0.6 of the set (0.5 in v24); cuts kept at 70%, as scored. v24 registers 0.78 of
# the suite's ModelNet40 virtual scans and 0.66 of its generated ones: train on whole views
# harder than the scored ones, where v26 trained on harder cuts (docs/method.md).
source:
  kind: generated
  family: primitives
  count: 300
  seed: 56000
  points: 16384
protocols:
  virtual_scan: 0.6
  virtual_scan_low_overlap: 0.2
  low_overlap_independent: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 5610
params:
  num_points: 1024
  view_angle_min: 60
  view_angle_max: 140
  min_overlap: 0.15
out: runs/scans/shards/v27-primitives-wide-1024
