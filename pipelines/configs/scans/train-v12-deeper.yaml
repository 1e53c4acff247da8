# Candidates v12 (issue 14, session 12), one of two run side by side at equal wall time (one
# thread each, the same shards, seed and schedule): v11 deepened from 3 to 5 attention layers, the 2 new ones starting as identities (pipelines/checkpoints.init_weights), so it starts from v11's function.
# The question: is the small model's size what holds the low-overlap K_c inliers at 0.17 from
# v4 to v11, while more data and steps moved them little? New pairs: datagen-v12-mix-1024.yaml.
# Session 13 ran it again after the machine was lost mid-run: 4,000 and 2,900 steps, on the two
# 1,024-point mixes only; both took 86 minutes (13:21 to 14:47, 2026-12-18, docs/model-history.md).
train_shards: runs/scans/shards/v11-mix-1024,runs/scans/shards/v12-mix-1024
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90,runs/scans/shards/val-lowoverlap
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 5
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 2900
lr: 1.0e-4
warmup_steps: 100
seed: 12
val_every: 2000
val_batches: 141
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v12-deeper
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
