# The from-scratch run at the paper's size (train-scratch-paper.yaml; docs/model-card.md, next
# idea 1), its primitives set: 4,000 unseen shapes (source seed 81000, in no other set) x 8 pairs =
# 32,000 pairs in v24's hard views (cameras 40 to 130 degrees apart, down to 20% shared surface).
# Sized for a Ray cluster (cluster/k8s/rayjob-datagen.yaml): on this 2-core machine the v24 sets
# made 2,400 pairs in about 4 minutes, so this one would take about an hour here.
source:
  kind: generated
  family: primitives
  count: 4000
  seed: 81000
  points: 16384
protocols:
  virtual_scan: 0.5
  virtual_scan_low_overlap: 0.3
  low_overlap_independent: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 256
seed: 8110
params:
  num_points: 1024
  view_angle_min: 40
  view_angle_max: 130
  min_overlap: 0.2
out: runs/scans/shards/scratch-primitives-1024
