# v29 candidates (issue 14, session 39): 150 unseen primitives shapes (seeds 61000..61149, in no
# other set), v24's hard views (cameras 40 to 130 degrees apart, overlap down to 20%) and its
# protocol mix. Fresh pairs of v24's own kind, so that the two v29 runs fine-tuned on them (the
# FPFH input and its control without it) differ only in the input.
source:
  kind: generated
  family: primitives
  count: 150
  seed: 61000
  points: 16384
protocols:
  virtual_scan: 0.5
  virtual_scan_low_overlap: 0.3
  low_overlap_independent: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 6310
params:
  num_points: 1024
  view_angle_min: 40
  view_angle_max: 130
  min_overlap: 0.2
out: runs/scans/shards/v29-primitives-hard-1024
