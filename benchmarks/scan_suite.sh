#!/usr/bin/env bash
# The realistic validation suite of issue 14 and docs/model-card.md: one model against
# FPFH + RANSAC (+ ICP) on the same pairs, per protocol, in one evaluator run each:
#   - virtual scans of the ModelNet40 subset's test split and of unseen generated shapes, of
#     both families (primitive-built and, since session 18, organic: datagen/shapes.py),
#   - low overlap with independent sampling, and partial + noise (the PRNet-style protocol),
#   - the real bun000 <-> bun045 pair, both directions, 16 subsample and pose draws each, whole
#     and (since session 24) with each scan cut by its own plane to 70% (real_low_overlap).
#   bash benchmarks/scan_suite.sh MODEL OUT_DIR [extra evaluate key=value ...]
# ROCNET_METHODS="rocnet rocnet_icp" runs only those (e.g. a second candidate on the same pairs).
set -euo pipefail
model=$1 out=$2; shift 2
data=${ROCNET_DATA:-../shared/data}
export RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
read -r -a methods <<< "${ROCNET_METHODS:-rocnet rocnet_icp fpfh_ransac fpfh_ransac_icp}"
# Virtual scans at 768 points per view (a 10,000-point shape's half seldom shows 1,024).
rocnet evaluate --model "$model" --methods "${methods[@]}" --out "$out/modelnet-scans" \
  --data virtual_scan \
  --source modelnet_resampled "$data/modelnet40_normal_resampled_subset" source.split=test \
  pairs=58 params.num_points=768 track=false "$@"
rocnet evaluate --model "$model" --methods "${methods[@]}" --out "$out/generated-scans" \
  --data virtual_scan --source generated source.count=32 source.seed=7 source.points=16384 \
  pairs=32 params.num_points=768 track=false "$@"
rocnet evaluate --model "$model" --methods "${methods[@]}" --out "$out/organic-scans" \
  --data virtual_scan --source generated source.family=organic source.count=32 source.seed=17 \
  source.points=16384 pairs=32 params.num_points=768 track=false "$@"
rocnet evaluate --model "$model" --methods "${methods[@]}" --out "$out/modelnet" \
  --data low_overlap_independent,partial_noise \
  --source modelnet_resampled "$data/modelnet40_normal_resampled_subset" source.split=test \
  pairs=58 track=false "$@"
rocnet evaluate --model "$model" --methods "${methods[@]}" --out "$out/bunny" \
  --data real,real_low_overlap --source scans "$data/bunny" pairs=32 track=false "$@"
