# Candidate v14 (issue 14, session 18): v12-continue's run (the v11 weights, v11's and v12's
# 1,024-point mixes, seed 12, 4,000 steps, lr 1e-4 with cosine decay to 1e-5, the 90-degree
# view-change turn) with one change: 3,200 pairs of organic shapes added to the 7,200
# (datagen-organic-mix-1024.yaml: detailed, asymmetric shapes, the same protocol mix). The
# question: do shapes with detail, where the fit can tell a wrong pose, teach the matching what
# primitive-built shapes cannot, on both shape families?
train_shards: runs/scans/shards/v11-mix-1024,runs/scans/shards/v12-mix-1024,runs/scans/shards/organic-mix-1024
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90,runs/scans/shards/val-lowoverlap
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 4000
lr: 1.0e-4
warmup_steps: 100
seed: 12
val_every: 2000
val_batches: 141
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v14-organic
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
