# Candidate v19 (issue 14, session 26): v18 trained on with twice its cut views.
# The question: does more of what moved v18 (cut virtual scans) move it further? 4,800 new pairs
# (datagen-v19-*.yaml: half cut views, 0.3 low overlap, one set cut to 60%) beside v18's own
# 4,800, from v18, at v18's turn, learning rate and schedule, for 4,000 steps (about an hour on
# 2 cores). Chosen by promote-cut.yaml against v18, as v18 was against v15.
train_shards: runs/scans/shards/v19-organic-cut-1024,runs/scans/shards/v19-sculpted-cut60-1024,runs/scans/shards/v18-organic-cut-1024,runs/scans/shards/v18-sculpted-cut-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 4000
lr: 1.0e-4
warmup_steps: 100
seed: 19
val_every: 2000
val_batches: 64
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v19-cut
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
