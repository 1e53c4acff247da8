# Pretrained model (issue 8): the shipped weights' training run. Every key is a field of
# pipelines/train.py:TrainConfig. The choice of size and point count is measured in
# the v1 model card (candidates A/B/C), in the git history of docs/model-card.md.
train_shards: runs/pretrained/shards/generated,runs/pretrained/shards/modelnet
val_shards: runs/pretrained/shards/val
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  sinkhorn_iters: 50
steps: 7000
lr: 1.0e-3
warmup_steps: 200
val_every: 500
val_batches: 48
checkpoint_every: 250
out_dir: runs/pretrained/train
tracking_uri: sqlite:///runs/pretrained/mlruns.db
model_name: rocnet-pretrained
