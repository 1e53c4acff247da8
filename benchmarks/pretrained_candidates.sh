#!/usr/bin/env bash
# Issue 8's model choice: three candidate configurations trained side by side for the same wall
# time (one thread each, all at once, so they share the 2 cores equally), validated on the same
# 768-point pairs. Reads val metrics and their wall-clock times back from each run's MLflow db.
#   bash benchmarks/pretrained_candidates.sh [MINUTES]
set -euo pipefail
minutes=${1:-12}
root=runs/pretrained/candidates
export OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
common=(--config pipelines/configs/pretrained/train.yaml steps=20000 val_every=150 val_batches=24
        checkpoint_every=0 register=false)
small=(model.dim=64 model.layers=3 "model.dgcnn_channels=[64,64,128]")
paper=(model.dim=96 model.layers=6 "model.dgcnn_channels=[64,64,128,256]")
s384=runs/pretrained/shards/generated,runs/pretrained/shards/modelnet
s768=runs/pretrained/shards768/generated,runs/pretrained/shards768/modelnet
launch() {  # name shards model-args...
  local name=$1 shards=$2; shift 2
  mkdir -p "$root/$name"
  timeout "${minutes}m" python pipelines/train.py "${common[@]}" "$@" train_shards="$shards" \
    out_dir="$root/$name" tracking_uri="sqlite:///$root/$name/mlruns.db" \
    > "$root/$name/log.txt" 2>&1 &
}
launch A-small-384 "$s384" "${small[@]}"
launch B-small-768 "$s768" "${small[@]}"
launch C-paper-384 "$s384" "${paper[@]}"
wait || true
python benchmarks/pretrained_curves.py "$root"
