# A held-out twin of datagen-val-large-scans.yaml (session 43): its protocol and parameters on 128
# new shapes (source seed 91000, in no other set), for the screen (benchmarks/screen.sh MODEL OUT
# runs/scans/shards/heldout). The datagen-val-* sets chose v24 over v22 and every candidate since
# was scored against v24 on them; a model chosen on a set scores above its level there, so these
# pairs, on which no model was chosen, compare the champion and a candidate fairly.
source:
  kind: generated
  family: primitives
  count: 128
  seed: 91000
  points: 16384
protocols:
  virtual_scan: 1.0
pairs_per_shape: 1
shard_size: 128
seed: 91001
params:
  num_points: 768
  turn_deg: 90
out: runs/scans/shards/heldout-large-scans
