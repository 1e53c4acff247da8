# v24 candidate (issue 14, session 33), new training pairs: 300 unseen primitive-built shapes
# (seeds 51000..51299, in no other set) seen from cameras 40 to 130 degrees apart (20 to 120 in
# every earlier set), pairs sharing down to 20% of the surface (30% before): hard views, not
# more shapes. v22's promotion run registers 0.37 of its whole virtual scans at 0.2 to 0.4
# overlap and 0.92 at 0.8 to 1 (docs/method.md, "Hard views"). Of this set's whole views,
# 56% share 0.2 to 0.6 of the surface (the validation's 51%) and 21% less (8%).
source:
  kind: generated
  family: primitives
  count: 300
  seed: 51000
  points: 16384
protocols:
  virtual_scan: 0.5
  virtual_scan_low_overlap: 0.3
  low_overlap_independent: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 5110
params:
  num_points: 1024
  view_angle_min: 40
  view_angle_max: 130
  min_overlap: 0.2
out: runs/scans/shards/v24-primitives-hard-1024
