# rocnet train: a small configuration that trains on these CPUs; every key is a field of
# pipelines/train.py:TrainConfig (override with key=value). The paper's settings: model at its
# defaults (d = 96, L = 6), lr 1e-4, 30 epochs clean / 80 epochs noisy (epochs=80).
train_shards: runs/datagen/shards
val_shards: null
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  sinkhorn_iters: 50
steps: 1000
lr: 1.0e-3
warmup_steps: 50
checkpoint_every: 100
val_every: 100
out_dir: runs/train
tracking_uri: sqlite:///runs/mlruns.db
