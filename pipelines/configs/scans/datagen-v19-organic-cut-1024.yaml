# Candidate v19 (issue 14, session 26), new training pairs 1/2: 300 organic generated shapes
# (seeds 27000..27299, in no other set) at 1,024 points per cloud. v18's cut views were the one
# change since v15 that moved a validation set by 20 pairs, and v18 saw its pairs less than once;
# so more of them, on new shapes: half cut virtual scans (virtual_scan_low_overlap), more low
# overlap than v18's mix (0.3 against 0.2), less of the whole views, partial + noise kept.
source:
  kind: generated
  family: organic
  count: 300
  seed: 27000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  low_overlap_independent: 0.3
  virtual_scan: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 2710
params:
  num_points: 1024
out: runs/scans/shards/v19-organic-cut-1024
