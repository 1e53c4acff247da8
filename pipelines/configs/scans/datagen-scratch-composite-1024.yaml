# The from-scratch run at the paper's size (train-scratch-paper.yaml; docs/model-card.md, next
# idea 1), its composite set: 4,000 unseen shapes (source seed 82000, in no other set) x 8 pairs =
# 32,000 pairs in v22's cut-heavy mix of composite shapes (bodies with parts sunk into them).
# Sized for a Ray cluster (cluster/k8s/rayjob-datagen.yaml): on this 2-core machine the v24 sets
# made 2,400 pairs in about 4 minutes, so this one would take about an hour here.
source:
  kind: generated
  family: composite
  count: 4000
  seed: 82000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 256
seed: 8210
params:
  num_points: 1024
out: runs/scans/shards/scratch-composite-1024
