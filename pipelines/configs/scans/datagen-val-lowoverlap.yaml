# Candidate v10 validation (3/3, beside the two turned sets): the low-overlap independent
# protocol on unseen generated shapes (seeds 950..), at the suite's 1,024 points per cloud, so that
# the choice sees the protocol v9 regressed on. Not the suite's pairs (ModelNet40 test split).
source:
  kind: generated
  count: 64
  seed: 950
  points: 16384
protocols:
  low_overlap_independent: 1.0
pairs_per_shape: 1
shard_size: 64
seed: 951
params:
  num_points: 1024
out: runs/scans/shards/val-lowoverlap
