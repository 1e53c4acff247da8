# The main job (`make demo`): every key is a field of pipelines/demo.py:DemoConfig, whose
# sections are the stages' own configs (pipelines/datagen.py, train.py, evaluate.py). Output
# paths and the tracking URI come from --workdir (default runs/demo). Override with key=value,
# e.g. train.steps=2000, or point train_data.source at ModelNet40:
#   train_data.source.kind=modelnet_h5 train_data.source.path=/data/modelnet40_ply_hdf5_2048
nproc: 2                      # torchrun processes (DDP over gloo on CPU, NCCL on GPU)
train_data:                   # training pairs: generated shapes, partial + noise (PRNet)
  source: {kind: generated, count: 240, seed: 0}
  protocols: {partial_noise: 1.0}
  pairs_per_shape: 8
  shard_size: 128
  seed: 0
  params: {num_points: 512, partial_points: 384}    # trained small: 2.4x faster per step
val_data:                     # unseen instances (shape seed 1), at the paper's size
  source: {kind: generated, count: 16, seed: 1}
  protocols: {partial_noise: 1.0}
  pairs_per_shape: 1
  shard_size: 16
  seed: 1
test_data:                    # unseen instances (shape seed 2), 1,024 points cropped to 768
  source: {kind: generated, count: 48, seed: 2}
  protocols: {partial_noise: 1.0}
  pairs_per_shape: 1
  shard_size: 24
  seed: 2
train:
  model: {dim: 64, layers: 3, dgcnn_channels: [64, 64, 128], sinkhorn_iters: 50}
  steps: 700
  lr: 1.0e-3
  warmup_steps: 50
  val_every: 350
  val_batches: 16
  checkpoint_every: 100
  model_name: rocnet
evaluate:
  methods: [rocnet, icp, fpfh_ransac]
  workers: 2
  promote: true
  promote_metric: recall_5deg_0.05
