# The paper's Table 2: clean data, partial overlap (ModelNet40, modelnet40_ply_hdf5_2048, official
# train/test split). The paper's settings: d = 96, L = 6, Adam at 1e-4 for 30 epochs, K_c = 256,
# r = 0.3, K_nn = 128. Run the whole pipeline with it on a GPU cluster:
#   python -m pipelines.demo --config pipelines/configs/paper-partial.yaml --workdir runs/paper-partial \
#     train_data.source.path=/data/modelnet40_ply_hdf5_2048 test_data.source.path=/data/modelnet40_ply_hdf5_2048 \
#     val_data.source.path=/data/modelnet40_ply_hdf5_2048   # ModelNet40 has no val split: DCP
#     validates on the test split too (other seeds)
# (RAY_ADDRESS / MLFLOW_TRACKING_URI for a cluster; nproc = GPUs per node.) No run of this
# configuration has been made yet: the numbers in the paper are its targets.
nproc: 8
train_data:
  source: {kind: modelnet_h5, path: data/modelnet40_ply_hdf5_2048, split: train}
  protocols: {partial: 1.0}
  pairs_per_shape: 30         # a fresh pose, crop and noise for every shape in every epoch
  shard_size: 256
  seed: 0
val_data:
  source: {kind: modelnet_h5, path: data/modelnet40_ply_hdf5_2048, split: test}
  protocols: {partial: 1.0}
  pairs_per_shape: 1
  shard_size: 256
  seed: 1
test_data:
  source: {kind: modelnet_h5, path: data/modelnet40_ply_hdf5_2048, split: test}
  protocols: {partial: 1.0}
  pairs_per_shape: 1
  shard_size: 256
  seed: 2
train:
  model: {}                   # the paper's defaults (rocnet/config.py:ModelConfig)
  epochs: 1                   # one pass over 30 pairs per shape = the paper's 30 epochs
  lr: 1.0e-4
  warmup_steps: 500
  val_every: 2000
  val_batches: 256
  checkpoint_every: 1000
  model_name: rocnet-paper-partial
evaluate:
  methods: [rocnet, rocnet_svd, rocnet_icp, icp, fpfh_ransac, fpfh_ransac_icp, fpfh_fgr]
  workers: 16
  promote: true
