#!/usr/bin/env bash
# Denser views than the promotion's shards hold (docs/method.md, "More points per training
# cloud"): virtual scans of 2,048 points a view from 32,768-point sources of 32 unseen generated
# shapes a set (primitive and organic whole views, organic cut views; source seeds 39, 49 and
# 59; DENSE_SET=replicate draws 96 other pairs, from seeds 139, 149 and 159), registered by
# MODEL at each pose.num_points N, the same pairs in every run. tests/pipelines/test_configs.py
# checks that no set's shapes are training shapes.
#   [DENSE_SET=first|replicate] bash benchmarks/dense_views.sh MODEL OUT_DIR N [N ...]
# Writes OUT_DIR/N/{prim-scans,organic-scans,organic-cut}/ (pairs.csv, report.md).
set -euo pipefail
model=$1 out=$2; shift 2
export RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
case "${DENSE_SET:-first}" in
  first) prim=39 organic=49 cut=59 ;;
  replicate) prim=139 organic=149 cut=159 ;;
  *) echo "DENSE_SET must be first or replicate, got ${DENSE_SET}" >&2; exit 2 ;;
esac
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
