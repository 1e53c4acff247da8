# v21 candidate (issue 14, session 30): v20 trained on with 2,400 pairs of even-density views
# (datagen-v21-even-cut-1024.yaml) beside v20's and v19's new pairs, at v20's turn, learning rate
# and schedule, for 2,400 steps. Chosen by promote-cut.yaml against v20, as v20 was against v19.
train_shards: runs/scans/shards/v21-even-cut-1024,runs/scans/shards/v20-detailed-cut-1024,runs/scans/shards/v19-organic-cut-1024,runs/scans/shards/v19-sculpted-cut60-1024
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
seed: 21
val_every: 1200
val_batches: 64
checkpoint_every: 200
precision: fp32
out_dir: runs/scans/train-v21-even
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
