# v22 candidate (issue 14, session 31): v21 trained on with 2,400 pairs of composite shapes
# (datagen-v22-composite-cut-1024.yaml: bodies with parts) beside v21's, v20's and v19's
# sculpted new pairs (v19's organic pairs, the oldest set, make way), at v21's turn, learning
# rate and schedule, for 2,400 steps. Chosen by promote-cut.yaml against v21, as v21 was
# against v20.
train_shards: runs/scans/shards/v22-composite-cut-1024,runs/scans/shards/v21-even-cut-1024,runs/scans/shards/v20-detailed-cut-1024,runs/scans/shards/v19-sculpted-cut60-1024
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
seed: 22
val_every: 1200
val_batches: 64
checkpoint_every: 200
precision: fp32
out_dir: runs/scans/train-v22-composite
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
