# Candidate v17 (issue 14, session 22): does batch noise hold the lineage back? v16's run (the
# v15 weights, the same 4,800 fresh pairs of 600 unseen shapes, the 90-degree view-change turn,
# the same validation) with 4 pairs per optimizer step (grad_accum) instead of 1, on as many
# pairs as v16: 1,250 steps (5,000 pairs), lr 2e-4 (sqrt of the batch times v16's 1e-4) with
# cosine decay to 1e-5. Launched as 1,750 steps, resumed from its step-150 checkpoint as 1,000
# and from its step-200 one as 1,250, as the session's time became known.
train_shards: runs/scans/shards/v16-primitives-mix-1024,runs/scans/shards/v16-organic-mix-1024,runs/scans/shards/v16-sculpted-mix-1024
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90,runs/scans/shards/val-lowoverlap
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 1250
grad_accum: 4
lr: 2.0e-4
min_lr_ratio: 0.05
warmup_steps: 25
seed: 17
val_every: 625
val_batches: 141
checkpoint_every: 50
precision: fp32
out_dir: runs/scans/train-v17-batch4
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
