# v28 candidate (issue 14, session 37), new training pairs at 1,536 points per view (1,024 in
# v24's sets): 300 unseen primitive-built shapes (seeds 58000..58299, in no other set) in v24's
# hard views (cameras 40 to 130 degrees apart, pairs sharing down to 20% of the surface), v24's
# protocol mix. One change from v24's data: more points per training cloud (session 36's next idea 2
# in docs/model-card.md). A view needs 1,536 visible points of the 16,384-point source: 266 of the
# 2,400 pairs were skipped, most of them low-overlap cut views (459 cut views made against v24's
# 699; docs/method.md, "More points per training cloud").
source:
  kind: generated
  family: primitives
  count: 300
  seed: 58000
  points: 16384
protocols:
  virtual_scan: 0.5
  virtual_scan_low_overlap: 0.3
  low_overlap_independent: 0.1
  partial_noise: 0.1
pairs_per_shape: 8
shard_size: 128
seed: 5810
params:
  num_points: 1536
  view_angle_min: 40
  view_angle_max: 130
  min_overlap: 0.2
out: runs/scans/shards/v28-primitives-hard-1536
