# Candidate v11 (issue 14, session 11): v10 (the shipped weights) trained on for 8,500 more steps,
# because v10's validation loss was still falling when its run ended (0.959 -> 0.906). Added:
# 3,200 fresh pairs of unseen generated shapes at 1,024 points per cloud, weighted to virtual
# scans and low overlap (datagen-v11-mix-1024.yaml), so the longer run sees new shapes and not
# only more epochs of the old ones. The same view-change turn (turn_deg: 90) as v8 to v10;
# lr 1e-4 with cosine decay to 1e-5. Every key is a field of TrainConfig.
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768,runs/scans/shards/lowoverlap-1024,runs/scans/shards/modelnet-lowoverlap-1024,runs/scans/shards/v11-mix-1024
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90,runs/scans/shards/val-lowoverlap
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 8500
lr: 1.0e-4
warmup_steps: 100
seed: 11
val_every: 2000
val_batches: 141
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v11-fresh
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
