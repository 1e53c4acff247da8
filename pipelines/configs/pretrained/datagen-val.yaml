# Pretrained model (issue 8), validation: unseen generated instances at the evaluation size
# (1,024 points, cropped to 768), partial + noise and low overlap with independent sampling.
source:
  kind: generated
  count: 48
  seed: 900
protocols:
  partial_noise: 0.5
  low_overlap_independent: 0.5
pairs_per_shape: 1
shard_size: 48
seed: 900
out: runs/pretrained/shards/val
