#!/usr/bin/env bash
# Denser views than the promotion's shards hold (docs/method.md, "More points per training
# cloud"): virtual scans of 2,048 points a view from 32,768-point sources of 32 unseen generated
# shapes a set (primitive and organic whole views, organic cut views; source seeds 39, 49 and
# 59; DENSE_SEEDS="139 149 159" draws another 96 pairs), registered by MODEL at each
# pose.num_points N, the same pairs in every run.
#   bash benchmarks/dense_views.sh MODEL OUT_DIR N [N ...]
# Writes OUT_DIR/N/{prim-scans,organic-scans,organic-cut}/ (pairs.csv, report.md).
set -euo pipefail
model=$1 out=$2; shift 2
export RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
read -r prim organic cut <<< "${DENSE_SEEDS:-39 49 59}"
for n in "$@"; do
  kv=(source.count=32 source.points=32768 pairs=32 params.num_points=2048 "pose.num_points=$n"
    track=false)
  rocnet evaluate --model "$model" --methods rocnet --out "$out/$n/prim-scans" \
    --data virtual_scan --source generated source.seed=$prim "${kv[@]}"
  rocnet evaluate --model "$model" --methods rocnet --out "$out/$n/organic-scans" \
    --data virtual_scan --source generated source.family=organic source.seed=$organic "${kv[@]}"
  rocnet evaluate --model "$model" --methods rocnet --out "$out/$n/organic-cut" \
    --data virtual_scan_low_overlap --source generated source.family=organic source.seed=$cut "${kv[@]}"
done
