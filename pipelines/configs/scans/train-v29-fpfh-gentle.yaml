# v29 candidate (issue 14, session 39), the FPFH input at a gentler rate: train-v29-fpfh.yaml
# with the network at 3e-5 (a third of v24's fine-tuning rate) and the FPFH MLP at 30 times it
# (9e-4). The runs at 1e-4 (FPFH and its control) ended below v24 on the 64 validation pairs of
# training (val loss 0.669 and 0.676 against v24's 0.655): the network drifted while the FPFH
# term grew. Same seed, data and schedule otherwise; chosen by promote-cut.yaml against v24
# only if it beats v24 on the validation screen.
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
lr: 3.0e-5
local_lr_scale: 30
warmup_steps: 100
seed: 29
val_every: 750
val_batches: 64
checkpoint_every: 100
precision: fp32
out_dir: runs/scans/train-v29-fpfh-gentle
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
register: true
