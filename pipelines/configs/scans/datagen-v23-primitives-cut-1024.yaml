# v23 candidate (issue 14, session 32), new training pairs: 300 unseen primitive-built shapes
# (seeds 49000..49299, in no other set) in v22's mix. The suite's weakest protocol is virtual
# scans of primitive-built shapes (0.62 within 5 deg with v22), and no primitive-built pairs
# have been trained on since v16; the promotion set's primitive pairs are a third of it.
source:
  kind: generated
  family: primitives
  count: 300
  seed: 49000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 4910
params:
  num_points: 1024
out: runs/scans/shards/v23-primitives-cut-1024
