# Candidate v10 (issue 14): v9 (the shipped weights) trained on with the low-overlap share of the
# training pairs raised from 25% to about 43%, because v9 regressed on the suite's low-overlap
# protocol (0.43 -> 0.29 without ICP). Added: the low-overlap independent protocol alone at the
# suite's 1,024 points per cloud on new generated shapes and on the subset's train split
# (datagen-lowoverlap-1024.yaml, datagen-modelnet-lowoverlap-1024.yaml). The same view-change turn
# (turn_deg: 90) as v8 and v9. lr 1.5e-4 with cosine decay to 1.5e-5. Validation: the turned
# validation pairs v8 and v9 were chosen on, and unseen low-overlap pairs
# (datagen-val-lowoverlap.yaml). Every key is a field of TrainConfig.
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768,runs/scans/shards/lowoverlap-1024,runs/scans/shards/modelnet-lowoverlap-1024
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90,runs/scans/shards/val-lowoverlap
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 8000
lr: 1.5e-4
warmup_steps: 100
seed: 10
val_every: 2000
val_batches: 141
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v10-lowoverlap
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
