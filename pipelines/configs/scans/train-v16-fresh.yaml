# Candidate v16 (issue 14, session 21): v15's run continued (the v15 weights, the 90-degree
# view-change turn, lr 1e-4 with cosine decay to 1e-5, v15's protocol mix) on 4,800 fresh pairs
# of 600 unseen shapes, 200 of each family (datagen-v16-{primitives,organic,sculpted}-mix-1024
# .yaml), none of which v15 has seen. v15's validation loss was still falling when its run
# ended (0.906 -> 0.882 from step 2,000 to 4,000). The question: do more steps on fresh shapes
# still buy matches?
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
steps: 5000
lr: 1.0e-4
warmup_steps: 100
seed: 16
val_every: 2500
val_batches: 141
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v16-fresh
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
