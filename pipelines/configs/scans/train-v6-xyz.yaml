# Issue 14, item 3: the DGCNN's input, side by side at equal wall time (both at once, one torch
# thread each, same shards, seed and schedule), both from scratch with the unsigned normal angle.
# "xyz" is the paper's first EdgeConv on [x_j - x_i, x_i], which must learn the rotations it
# sees; "ppf" feeds it point-pair features of the xyz kNN graph, so the whole network is
# rotation-invariant (docs/method.md). Every key is a field of pipelines/train.py:TrainConfig.
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768,runs/scans/shards/generated,runs/scans/shards/modelnet
val_shards: runs/scans/shards/val-generated,runs/scans/shards/val-modelnet
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  dgcnn_input: xyz
  sinkhorn_iters: 50
  normal_angle: unsigned
steps: 7500  # planned 4500, raised to 7500 at step 250; both stopped at step 2,000 (docs/method.md)
lr: 5.0e-4
warmup_steps: 200
seed: 6
val_every: 750
val_batches: 71
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v6-xyz
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-xyz
