# Candidate v9 (issue 14): v8 (the shipped weights) trained on with the same view-change turn
# (turn_deg: 90), because v8's validation loss was still falling when its run ended. Only the
# 768-point shards (the validation and inference size) of v8's four; lr restarts lower, 2e-4 with
# cosine decay to 2e-5. Validation: the turned validation pairs v8 was chosen on
# (datagen-val-*-turn90.yaml). Every key is a field of TrainConfig.
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 10000
lr: 2.0e-4
warmup_steps: 100
seed: 9
val_every: 1500
val_batches: 77
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v9-turn90-longer
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
