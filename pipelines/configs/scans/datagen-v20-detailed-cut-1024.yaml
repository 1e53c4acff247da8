# v20 (issue 14; configured in session 28, shipped in session 29), new training pairs: 300
# detailed generated shapes (the organic shapes with fine relief, source.family: detailed; seeds
# 45000..45299, in no other set) at 1,024 points per cloud, in v19's mix (half cut virtual
# scans). The question: does training on surface relief, which real scans have and the other
# families lack, move the matches? (docs/method.md, "Surface relief": by as much as more data.)
source:
  kind: generated
  family: detailed
  count: 300
  seed: 45000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 4510
params:
  num_points: 1024
out: runs/scans/shards/v20-detailed-cut-1024
