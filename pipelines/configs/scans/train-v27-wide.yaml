# v27 candidate (issue 14, session 36): v24 trained on for 2,400 steps with harder whole views
# (datagen-v27-organic-wide-1024.yaml, datagen-v27-primitives-wide-1024.yaml: cameras 60 to 140
# degrees apart, overlap down to 15%, whole views 0.6 of each set, cuts at 70%) beside v24's
# two hard-view sets and v23's composite pairs, at v24's turn, learning rate and schedule. One
# change from v24's recipe: the whole views, harder and more of them (4,800 pairs, none
# skipped). Chosen by promote-cut.yaml against v24: not promoted, 1,182 against 1,201 of 1,536
# (docs/method.md, "Harder whole views in training").
train_shards: runs/scans/shards/v27-organic-wide-1024,runs/scans/shards/v27-primitives-wide-1024,runs/scans/shards/v24-primitives-hard-1024,runs/scans/shards/v24-organic-hard-1024,runs/scans/shards/v23-composite-cut-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 2400
lr: 1.0e-4
warmup_steps: 100
seed: 27
val_every: 1200
val_batches: 64
checkpoint_every: 200
precision: fp32
out_dir: runs/scans/train-v27-wide
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
