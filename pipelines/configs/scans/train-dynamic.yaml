# Shipped model v2 (issue 14): fine-tune the v1 weights on virtual scans mixed with the easy
# protocols. Two candidates side by side at equal wall time, one CPU thread each: the paper's
# dynamic DGCNN graph and a static xyz graph (docs/method.md). Every key is a field of
# pipelines/train.py:TrainConfig. fp32: bf16 autocast was not faster for this model size on the
# 2-core AMX Xeon (docs/benchmarks.md).
train_shards: runs/scans/shards/generated,runs/scans/shards/modelnet
val_shards: runs/scans/shards/val-generated,runs/scans/shards/val-modelnet
init_from: rocnet/weights/rocnet-small.pt
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 9000
lr: 5.0e-4
warmup_steps: 200
val_every: 1000
val_batches: 71
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-dynamic
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-dynamic
