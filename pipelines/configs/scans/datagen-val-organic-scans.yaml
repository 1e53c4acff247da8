# Validation of organic shapes (issue 14, session 18), 1/2: 256 turned virtual-scan pairs of
# unseen organic generated shapes (source.family: organic, seeds 15000..15255: no training or
# suite shape), as datagen-val-large-scans.yaml draws them of primitive shapes. Organic shapes
# are detailed and asymmetric, so the fit can tell a right pose from a wrong one: a set where
# recall measures the matches more than the ambiguity of smooth, symmetric parts.
source:
  kind: generated
  family: organic
  count: 256
  seed: 15000
  points: 16384
protocols:
  virtual_scan: 1.0
pairs_per_shape: 1
shard_size: 128
seed: 15001
params:
  num_points: 768
  turn_deg: 90
out: runs/scans/shards/val-organic-scans
