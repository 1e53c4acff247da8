# v24 candidate (issue 14, session 33): v22 trained on for 2,400 steps with 4,800 pairs of hard
# views (datagen-v24-primitives-hard-1024.yaml, datagen-v24-organic-hard-1024.yaml: cameras 40
# to 130 degrees apart, overlap down to 20%) beside v23's and v22's new pairs, at v22's turn,
# learning rate and schedule. Not more shapes or steps (v23 said those stopped paying) but the
# views the network fails on. Chosen by promote-cut.yaml against v22.
train_shards: runs/scans/shards/v24-primitives-hard-1024,runs/scans/shards/v24-organic-hard-1024,runs/scans/shards/v23-composite-cut-1024,runs/scans/shards/v22-composite-cut-1024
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
seed: 24
val_every: 1200
val_batches: 64
checkpoint_every: 200
precision: fp32
out_dir: runs/scans/train-v24-hard
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
