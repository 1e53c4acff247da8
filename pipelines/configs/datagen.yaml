# rocnet datagen: generated shapes (no download) -> partial + noise pairs (after PRNet; docs/data.md
# says where it differs: each cloud gets its own noise after cropping).
# Every key is a field of pipelines/datagen.py:DatagenConfig; override with key=value, e.g.
#   rocnet datagen source.kind=modelnet_h5 source.path=/data/modelnet40_ply_hdf5_2048
source:
  kind: generated
  count: 240
protocols:
  partial_noise: 1.0
pairs_per_shape: 4
shard_size: 64
seed: 0
out: runs/datagen/shards
