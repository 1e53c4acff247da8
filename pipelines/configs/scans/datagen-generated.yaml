# Shipped model v2 (issue 14), training pairs 1/2: generated shapes, dense (16,384 points) so
# that each virtual scan draws from a surface denser than its 512 returns. Mostly virtual scans,
# with the easy protocols mixed in so that they do not regress (the calibration in issue 14).
source:
  kind: generated
  count: 480
  seed: 100            # shape seeds 100..: disjoint from the demo's, the tests' and validation's
  points: 16384
protocols:
  virtual_scan: 0.6
  partial_noise: 0.15
  low_overlap_independent: 0.25
pairs_per_shape: 16
shard_size: 128
seed: 300
params:
  num_points: 512
  partial_points: 384
out: runs/scans/shards/generated
