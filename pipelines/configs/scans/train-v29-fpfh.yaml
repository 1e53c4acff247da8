# v29 candidate (issue 14, session 39): v24 fine-tuned for 1,500 steps on 2,400 fresh pairs of
# v24's hard views (datagen-v29-{primitives,organic}-hard-1024.yaml), with each point's FPFH added to its descriptor (model.local_features: fpfh, the MLP starting at zero so the run starts from v24's function).
# The FPFH MLP learns at 20 times the rate (local_lr_scale): a first run at the base rate was
# stopped at step 1,050, its FPFH term still below 1% of the descriptor's norm. Same seed, data
# and schedule as the control. Chosen by promote-cut.yaml against v24 only if it beats the
# control on the validation screen.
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
  local_features: fpfh
steps: 1500
lr: 1.0e-4
local_lr_scale: 20
warmup_steps: 100
seed: 29
val_every: 750
val_batches: 64
checkpoint_every: 100
precision: fp32
out_dir: runs/scans/train-v29-fpfh
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
register: true
