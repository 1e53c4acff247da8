# Candidate v8 (issue 14): the shipped v4 weights trained on the same shards with every target
# turned by up to 90 degrees about a random axis (turn_deg), on top of the shards' pose (0 to 45
# degrees per axis). Real scans come each in its own sensor's frame, so a real pair differs by
# its view change as well as by the pose; the Bunny pairs of the suite turn by 62 degrees
# (median, up to 82), the training pairs of v4 by 42 (up to 65), and v4 registers none beyond
# 70 degrees (docs/method.md, "The view change"). Validation: the turned copies of v4's
# validation pairs (datagen-val-*-turn90.yaml). Every key is a field of TrainConfig.
train_shards: runs/scans/shards/generated-768,runs/scans/shards/modelnet-768,runs/scans/shards/generated,runs/scans/shards/modelnet
val_shards: runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90
init_from: rocnet/weights/rocnet-small.pt
turn_deg: 90
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  dgcnn_graph: dynamic
  sinkhorn_iters: 50
steps: 10000  # planned 12000; set to 10,000 at step 250, 14,000 at step 2,500, 12,000 at step 2,750 and 10,000 at step 5,000, as the speed became known
lr: 3.0e-4
warmup_steps: 100
seed: 8
val_every: 1500
val_batches: 77
checkpoint_every: 250
precision: fp32
out_dir: runs/scans/train-v8-turn90
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
