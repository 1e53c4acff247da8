# Shipped model v3 (issue 14): the v2 weights trained on for longer on the same scan shards
# (v2's validation loss was still falling, 1.10 -> 0.87, when its 8,000 steps ran out). A new
# seed reads the shards in a new order; a lower peak learning rate because it starts trained.
# Every key is a field of pipelines/train.py:TrainConfig. fp32: bf16 autocast was not faster for
# this model size on the 2-core AMX Xeon (docs/benchmarks.md).
train_shards: runs/scans/shards/generated,runs/scans/shards/modelnet
val_shards: runs/scans/shards/val-generated,runs/scans/shards/val-modelnet
init_from: rocnet/weights/rocnet-small.pt
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 7000
lr: 3.0e-4
warmup_steps: 100
seed: 1
val_every: 1000
val_batches: 71
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v3
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-dynamic
