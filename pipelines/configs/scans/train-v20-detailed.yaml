# v20 (issue 14; configured in session 28, trained and shipped in session 29): v19 trained on
# with 2,400 pairs of detailed shapes (datagen-v20-detailed-cut-1024.yaml: organic shapes with
# fine relief, v19's mix) beside v19's own 4,800 new pairs, at v19's turn, learning rate and
# schedule, for 2,400 steps (28 minutes on 2 cores in session 29). Chosen by promote-cut.yaml
# against v19, as v19 was against v18 (docs/model-card.md).
train_shards: runs/scans/shards/v20-detailed-cut-1024,runs/scans/shards/v19-organic-cut-1024,runs/scans/shards/v19-sculpted-cut60-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 2400
lr: 1.0e-4
warmup_steps: 100
seed: 20
val_every: 1200
val_batches: 64
checkpoint_every: 200
precision: fp32
out_dir: runs/scans/train-v20-detailed
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
