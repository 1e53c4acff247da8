# v29 candidate (issue 14, session 39): v24 fine-tuned for 1,500 steps on 2,400 fresh pairs of
# v24's hard views (datagen-v29-{primitives,organic}-hard-1024.yaml), the control: the same run without the FPFH input.
# Ran beside the FPFH run, one thread, same seed, data and schedule. Chosen by
# promote-cut.yaml against v24 only if it beats the control on the validation screen.
train_shards: runs/scans/shards/v29-primitives-hard-1024,runs/scans/shards/v29-organic-hard-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 1500
lr: 1.0e-4
warmup_steps: 100
seed: 29
val_every: 750
val_batches: 64
checkpoint_every: 100
precision: fp32
out_dir: runs/scans/train-v29-control
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
register: false
