# v28 candidate (issue 14, session 37): v24 trained on for 1,600 steps with 4,405 pairs at 1,536
# points per view (datagen-v28-organic-hard-1536.yaml, datagen-v28-primitives-hard-1536.yaml:
# v24's hard views and protocol mix on unseen shapes), at v24's turn, learning rate and
# schedule. One change from v24's recipe: more points per training cloud (1,024 in v24's
# sets); 1,600 steps at 1,536 points take about 1.5 times the wall time of v24's 2,400 at 1,024.
# Chosen by promote-cut.yaml against v24: not promoted, 1,185 against 1,201 of 1,536
# (docs/method.md, "More points per training cloud").
train_shards: runs/scans/shards/v28-organic-hard-1536,runs/scans/shards/v28-primitives-hard-1536
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 1600
lr: 1.0e-4
warmup_steps: 100
seed: 28
val_every: 800
val_batches: 64
checkpoint_every: 200
precision: fp32
out_dir: runs/scans/train-v28-points
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
