# Candidate v18 (issue 14, session 25): v15 fine-tuned on views that a scanner sees only part of.
# The question: v15 registers the real Bunny at full overlap (1.00) but only 0.62 of it with
# each scan cut to 70% (FPFH + RANSAC: 0.91), and no training pair so far was both a single view
# and cut. The 4,800 new pairs (datagen-v18-{organic,sculpted}-cut-1024.yaml) are half
# virtual_scan_low_overlap, beside whole virtual scans, low overlap and some partial + noise.
# Same turn, learning rate and schedule as v15; v15's own training shards are not rebuilt.
train_shards: runs/scans/shards/v18-organic-cut-1024,runs/scans/shards/v18-sculpted-cut-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 4500
lr: 1.0e-4
warmup_steps: 100
seed: 18
val_every: 2250
val_batches: 64
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v18-cut
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
