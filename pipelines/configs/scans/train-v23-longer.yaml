# v23 candidate (issue 14, session 32): v22 trained on for 4,800 steps, twice as long as
# v19..v22's 2,400, with 4,800 new pairs (datagen-v23-primitives-cut-1024.yaml: primitive-built
# shapes, none trained on since v16; datagen-v23-composite-cut-1024.yaml: more composite shapes)
# beside v22's, v21's and v20's (v19's sculpted pairs, the oldest set, make way), at v22's turn
# and learning rate. Each fine-tune so far saw a quarter of a pass and new pairs acted as more
# data: does a longer run on more of it move the suite further? Chosen by promote-cut.yaml
# against v22.
train_shards: runs/scans/shards/v23-primitives-cut-1024,runs/scans/shards/v23-composite-cut-1024,runs/scans/shards/v22-composite-cut-1024,runs/scans/shards/v21-even-cut-1024,runs/scans/shards/v20-detailed-cut-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 4800
lr: 1.0e-4
warmup_steps: 100
seed: 23
val_every: 1200
val_batches: 64
checkpoint_every: 200
precision: fp32
out_dir: runs/scans/train-v23-longer
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
