# Validation of organic shapes (issue 14, session 25), 3/3: 256 turned virtual-scan pairs of
# unseen organic generated shapes (seeds 26000..26255: no training or suite shape), each view
# then cut by its own random plane to 70% (virtual_scan_low_overlap): partial views at partial
# overlap, the kind of real pair the model is weakest on (the Bunny cut to 70%: docs/model-card.md).
source:
  kind: generated
  family: organic
  count: 256
  seed: 26000
  points: 16384
protocols:
  virtual_scan_low_overlap: 1.0
pairs_per_shape: 1
shard_size: 128
seed: 26001
params:
  num_points: 1024
  turn_deg: 90
out: runs/scans/shards/val-organic-cut
