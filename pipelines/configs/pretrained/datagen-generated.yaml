# Pretrained model (issue 8), training pairs 1/2: generated shapes, a mix of protocols at
# 512 points per cloud (cropped to 384; trained small, applied at 768 - see the v1 model card,
# in the git history of docs/model-card.md).
source:
  kind: generated
  count: 480
  seed: 100            # shape seeds 100..: disjoint from the demo's and the tests' seeds 0-1
protocols:
  partial_noise: 0.4
  independent: 0.2
  low_overlap_independent: 0.4
pairs_per_shape: 8
shard_size: 128
seed: 100
params:
  num_points: 512
  partial_points: 384
out: runs/pretrained/shards/generated
