# v26 candidate (issue 14, session 35), new training pairs: 300 unseen primitive-built shapes
# (seeds 54000..54299, in no other set) in v24's hard views (cameras 40 to 130 degrees apart,
# overlap down to 20%), but every cut pair cut harder: each cloud keeps 60% of its points where
# every earlier set kept 70% (the suite's and the promotion's cut protocols keep 70%), and cut
# pairs are half the set (0.4 before). v24 misses 17 of the suite's 58 low-overlap pairs and 6 of
# the 32 real Bunny views cut to 70%: train on cuts harder than the ones it is scored on.
source:
  kind: generated
  family: primitives
  count: 300
  seed: 54000
  points: 16384
protocols:
  virtual_scan: 0.4
  virtual_scan_low_overlap: 0.35
  low_overlap_independent: 0.15
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 5410
params:
  num_points: 1024
  view_angle_min: 40
  view_angle_max: 130
  min_overlap: 0.2
  keep_ratio: 0.6
out: runs/scans/shards/v26-primitives-cut60-1024
