#!/usr/bin/env bash
# Multi-node DDP training on SLURM: one torchrun per node, c10d rendezvous on the first node.
#   sbatch --nodes 4 cluster/slurm/train.sbatch pipelines/configs/train.yaml steps=20000
#SBATCH --job-name=rocnet-train
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --gpus-per-node=8
#SBATCH --cpus-per-task=32
#SBATCH --time=24:00:00
#SBATCH --output=%x-%j.out
set -euo pipefail
CONFIG=${1:?usage: sbatch train.sbatch CONFIG [key=value ...]}
shift
export MLFLOW_TRACKING_URI=${MLFLOW_TRACKING_URI:?set the tracking server, e.g. http://mlflow.internal:5000}
export MLFLOW_DISABLE_TELEMETRY=true RAY_USAGE_STATS_ENABLED=0
export OMP_NUM_THREADS=${OMP_NUM_THREADS:-8}
export TORCH_NCCL_ASYNC_ERROR_HANDLING=1    # fail fast instead of hanging on a lost rank
export ROCNET_DIST_TIMEOUT=${ROCNET_DIST_TIMEOUT:-600}  # s to form the group / for one collective
# export NCCL_SOCKET_IFNAME=ib0 NCCL_IB_HCA=mlx5   # site-specific interconnect settings
HEAD=$(scontrol show hostnames "$SLURM_JOB_NODELIST" | head -n 1)
srun --kill-on-bad-exit=1 python -m torch.distributed.run \
  --nnodes="$SLURM_NNODES" --nproc-per-node="${SLURM_GPUS_PER_NODE:-8}" \
  --rdzv-backend=c10d --rdzv-endpoint="$HEAD:29500" --rdzv-id="$SLURM_JOB_ID" \
  --max-restarts=3 \
  pipelines/train.py --config "$CONFIG" --resume "$@"
