# Candidate v15 (issue 14, session 19): v14's run continued (the v14 weights, v11's, v12's and
# the organic 1,024-point mixes, the 90-degree view-change turn, lr 1e-4 with cosine decay to
# 1e-5) with one change: 3,200 pairs of sculpted shapes added to the 10,400
# (datagen-sculpted-mix-1024.yaml: organic bodies with flat faces, thin rods and handles, the
# same protocol mix). The question: do the parts real objects have and organic bodies lack
# (flat faces beside curved ones, thin parts, holes) teach matching that carries over to the
# validation shapes, which have none of them, and to the scan suite?
train_shards: runs/scans/shards/v11-mix-1024,runs/scans/shards/v12-mix-1024,runs/scans/shards/organic-mix-1024,runs/scans/shards/sculpted-mix-1024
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
seed: 15
val_every: 2000
val_batches: 141
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v15-sculpted
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
