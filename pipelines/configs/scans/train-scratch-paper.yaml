# The run this machine cannot make (docs/model-card.md, next idea 1): the paper's model (d = 96,
# L = 6, DGCNN 64-64-128-256, 100 Sinkhorn iterations: ModelConfig's defaults) trained from
# scratch, on GPUs, on 96,000 pairs of v24's kind (datagen-scratch-{organic,primitives,
# composite}-1024.yaml), with v24's turn and validation sets. Every shipped model so far is the
# small model (d = 64, L = 3) fine-tuned on 2 CPU cores; v25 to v29 say that model has stopped
# moving. Not run here: on this machine a step of 8 pairs at this size takes about 20 s
# (docs/method.md, "A recipe for the paper's size"), so it is sized for a cluster:
#   sbatch --nodes 2 cluster/slurm/train.sbatch pipelines/configs/scans/train-scratch-paper.yaml
# 4 GPUs x 8 accumulated pairs = 32 pairs a step, 30 epochs = 90,000 steps (steps follow the
# world size). Batch 1: the partial + noise clouds hold 768 points, the views 1,024, and a batch
# holds clouds of one size.
# The FPFH input from the start: model.local_features=fpfh (computed on the CPU in each forward).
# Then `rocnet evaluate --config pipelines/configs/scans/promote-cut.yaml` against v24.
train_shards: runs/scans/shards/scratch-organic-1024,runs/scans/shards/scratch-primitives-1024,runs/scans/shards/scratch-composite-1024
val_shards: runs/scans/shards/val-organic-scans,runs/scans/shards/val-organic-lowoverlap,runs/scans/shards/val-organic-cut
turn_deg: 90
epochs: 30
batch_size: 1
grad_accum: 8
lr: 1.0e-4
warmup_steps: 2000
seed: 30
val_every: 2000
val_batches: 64
checkpoint_every: 1000
precision: auto
out_dir: runs/scans/train-scratch-paper
tracking_uri: sqlite:///runs/scans/mlruns.db
model_name: rocnet-scans-turn90
