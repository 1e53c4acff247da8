# v23 candidate (issue 14, session 32), new training pairs: 300 more unseen composite shapes
# (seeds 50000..50299, in no other set) in v22's mix. v22's composite pairs acted as more data
# (docs/method.md, "Shapes of parts"); this set is more of the same, for a longer run.
source:
  kind: generated
  family: composite
  count: 300
  seed: 50000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 5010
params:
  num_points: 1024
out: runs/scans/shards/v23-composite-cut-1024
