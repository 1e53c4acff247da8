# v30 candidate (issue 14, session 44): the v29 control run (train-v29-control.yaml) with every pair
# seen in a frame turned by up to 180 degrees, both clouds alike (frame_deg): the network loses
# its hold on the source shape's own frame, which no user's scan is in. Compared with the control
# and v24 on the screen, in the shapes' frames and in turned ones (benchmarks/screen.sh).
train_shards: runs/scans/shards/v29-primitives-hard-1024,runs/scans/shards/v29-organic-hard-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
frame_deg: 180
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
out_dir: runs/scans/train-v30-frames
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
register: false
