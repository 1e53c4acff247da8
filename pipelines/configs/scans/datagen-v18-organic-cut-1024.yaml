# Candidate v18 (issue 14, session 25), new training pairs 1/2: 300 organic generated shapes
# (seeds 24000..24299, in no other set) at 1,024 points per cloud. Half the pairs are virtual
# scans cut by a plane each (virtual_scan_low_overlap: a scanner that sees only part of the
# object, as the real Bunny cut to 70% per scan), beside the mix the earlier candidates were
# trained on (whole virtual scans, low overlap, some partial + noise so it is not forgotten).
source:
  kind: generated
  family: organic
  count: 300
  seed: 24000
  points: 16384
protocols:
  virtual_scan_low_overlap: 0.5
  virtual_scan: 0.2
  low_overlap_independent: 0.2
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 2410
params:
  num_points: 1024
out: runs/scans/shards/v18-organic-cut-1024
