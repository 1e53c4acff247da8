# Issue 14, item 3: a rotation-invariant model from the shipped v4 weights. Every weight but the
# first DGCNN layer's comes from v4 (pipelines/checkpoints.py:init_weights); that layer now sees
# point-pair features of the xyz kNN graph (dgcnn_input: ppf). Two candidates side by side at
# equal wall time (both at once, one torch thread each, same shards, seed and schedule): the
# paper's dynamic feature-space graph, and the static xyz graph in every layer, which keeps the
# invariant descriptors spatially local. Every key is a field of pipelines/train.py:TrainConfig.
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768,runs/scans/shards/generated,runs/scans/shards/modelnet
val_shards: runs/scans/shards/val-generated,runs/scans/shards/val-modelnet
init_from: rocnet/weights/rocnet-small.pt
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  dgcnn_input: ppf
  sinkhorn_iters: 50
  normal_angle: unsigned
steps: 4000  # stopped at step 1,236, behind the static candidate at the step-1,000 validation (docs/method.md)
lr: 3.0e-4
warmup_steps: 200
seed: 7
val_every: 1000
val_batches: 71
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v7-ppf-dynamic
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-ppf-dynamic
