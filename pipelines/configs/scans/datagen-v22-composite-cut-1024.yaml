# v22 candidate (issue 14, session 31), new training pairs: 300 unseen composite shapes (seeds
# 48000..48299, in no other set; source.family: composite, docs/data.md) in v21's mix: bodies
# with parts sunk into them, which meet in concave creases and hide one another from a camera,
# as a real object's head, limbs and ears do and no other generated family's parts do. Measured
# first (session 31, docs/method.md, "Shapes of parts"): v21 registers fewer of their cut views
# than of organic ones at the same overlap, as it registers fewer of the real Bunny's cut draws
# at 0.4 to 0.6 overlap. Does training on them help there?
source:
  kind: generated
  family: composite
  count: 300
  seed: 48000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 4810
params:
  num_points: 1024
out: runs/scans/shards/v22-composite-cut-1024
