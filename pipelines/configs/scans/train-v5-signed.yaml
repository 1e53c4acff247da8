# Issue 14, item 3: the normal-angle sign, side by side at equal wall time (both at once, one
# torch thread each, same shards, seed and schedule), from the v4 weights. "signed" is the
# paper's angle between eq. (1)'s sign-fixed normals (v4 trained on for 2,500 more steps: the
# control, and "longer training"); "unsigned" feeds min(theta, pi - theta), blind to the sign
# that eq. (1) flips between independently sampled views (docs/method.md). Every key is a field
# of pipelines/train.py:TrainConfig.
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768,runs/scans/shards/generated,runs/scans/shards/modelnet
val_shards: runs/scans/shards/val-generated,runs/scans/shards/val-modelnet
init_from: rocnet/weights/rocnet-small.pt
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
  normal_angle: signed
steps: 2500  # planned 4000; resumed at step 750 with 2500 (hypervisor steal: up to half the CPU)
lr: 3.0e-4
warmup_steps: 100
seed: 5
val_every: 1000
val_batches: 71
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v5-signed
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-signed
