# The larger validation (issue 14), 3/3: 256 partial + noise pairs (the PRNet-style protocol) of
# unseen generated shapes (seeds 8000..8255), so that a candidate that forgets that protocol is
# not chosen over one that keeps it (v10 lost one suite pair to it in session 10).
source:
  kind: generated
  count: 256
  seed: 8000
  points: 16384
protocols:
  partial_noise: 1.0
pairs_per_shape: 1
shard_size: 128
seed: 8001
params:
  num_points: 1024
out: runs/scans/shards/val-large-partial
