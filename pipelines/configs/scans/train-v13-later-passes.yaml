# Candidate v13 (issue 14, session 17): v12-continue's run (the v11 weights, v11's and v12's
# 1,024-point mixes, seed 12, 4,000 steps, lr 1e-4 with cosine decay to 1e-5, the 90-degree
# view-change turn) with one change: a quarter of the pairs posed as a later network pass sees
# them (later_pass_share): the source moved by the true pose spoilt by up to 20 degrees and 0.1
# radii, so that passes 2 and 3 (PoseConfig.passes, since session 15) meet pairs like those they
# were trained on. The question: do they then bring the near misses (5 to 20 degrees off) in?
train_shards: runs/scans/shards/v11-mix-1024,runs/scans/shards/v12-mix-1024
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90,runs/scans/shards/val-lowoverlap
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
later_pass_share: 0.25
later_pass_deg: 20
later_pass_offset: 0.1
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 4000
lr: 1.0e-4
warmup_steps: 100
seed: 12
val_every: 2000
val_batches: 141
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v13-later-passes
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
