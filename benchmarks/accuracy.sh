#!/usr/bin/env bash
# The accuracy tables of docs/benchmarks.md and docs/model-card.md: one model against the
# Open3D baselines on the same pairs, on the ModelNet40 subset's test split (clean, partial,
# partial + noise, low overlap with independent sampling) and on the real bun000/bun045 pair.
#   bash benchmarks/accuracy.sh MODEL OUT_DIR [extra evaluate key=value ...]
set -euo pipefail
model=$1 out=$2; shift 2
data=${ROCNET_DATA:-../shared/data}
export RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
methods=(rocnet rocnet_icp icp fpfh_ransac fpfh_ransac_icp fpfh_fgr)
rocnet evaluate --model "$model" --methods "${methods[@]}" --out "$out/modelnet" \
  --data clean,partial,partial_noise,low_overlap_independent \
  --source modelnet_resampled "$data/modelnet40_normal_resampled_subset" source.split=test \
  pairs=58 track=false "$@"
rocnet evaluate --model "$model" --methods "${methods[@]}" --out "$out/bunny" \
  --data real --source scans "$data/bunny" pairs=8 track=false "$@"
