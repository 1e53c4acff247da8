# Shipped model v4 (issue 14): the v3 weights trained on new views at 768 points per cloud
# (datagen-*-768.yaml: 640 new generated shapes and new views of the ModelNet40 train split),
# mixed with v2/v3's 512-point shards, so that one model sees two scanner densities. Every key is
# a field of pipelines/train.py:TrainConfig. fp32: bf16 autocast was not faster for this model
# size on the 2-core AMX Xeon (docs/benchmarks.md).
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768,runs/scans/shards/generated,runs/scans/shards/modelnet
val_shards: runs/scans/shards/val-generated,runs/scans/shards/val-modelnet
init_from: rocnet/weights/rocnet-small.pt
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 5000  # planned 6000; resumed at step 250 with 8500, at 750 with 7000 and at 2000 with
# 5000 as the shared machine's speed became known: the run that made v4
lr: 3.0e-4
warmup_steps: 100
seed: 2
val_every: 1000
val_batches: 71
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v4
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-dynamic
