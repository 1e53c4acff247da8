# The registration demo: a small RoCNet trained for a few minutes on generated shapes under the
# partial + noise protocol, then tested on a pair of an unseen instance. Every key is a field of
# pipelines/demo.py:DemoConfig (unknown keys are rejected); override with key=value.
steps: 500
lr: 1.0e-3
train_points: 512       # the crop keeps 3/4 of them (384), as 768 of 1024 in the paper
test_points: 1024
test_pairs: 8          # unseen instances (shape seed 0) registered after training
protocol: partial_noise
seed: 0
model:
  dim: 64
  layers: 3
  dgcnn_channels: [64, 64, 128]
  sinkhorn_iters: 50
pose:
  ransac_iters: 500
