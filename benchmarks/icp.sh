#!/usr/bin/env bash
# ICP precision side by side (issue 16, docs/benchmarks.md): RoCNet + ICP and FPFH + RANSAC +
# ICP through the one refinement (rocnet.registration.icp_refine: whole clouds, local normals,
# coarse-to-fine thresholds), then again with a single 0.05 stage, on the same pairs: partial +
# noise on the ModelNet40 subset's test split, and the real bun000 <-> bun045 pair.
#   bash benchmarks/icp.sh MODEL OUT_DIR
set -euo pipefail
model=$1 out=$2; shift 2
data=${ROCNET_DATA:-../shared/data}
export RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
for schedule in "[1.0]" "[1.0,0.5,0.25]"; do
  tag=$([ "$schedule" = "[1.0]" ] && echo single || echo schedule)
  rocnet evaluate --model "$model" --methods rocnet_icp fpfh_ransac_icp --out "$out/$tag-modelnet" \
    --data partial_noise --source modelnet_resampled "$data/modelnet40_normal_resampled_subset" \
    source.split=test pairs=29 track=false "pose.icp_schedule=$schedule" "$@"
  rocnet evaluate --model "$model" --methods rocnet_icp fpfh_ransac_icp --out "$out/$tag-bunny" \
    --data real --source scans "$data/bunny" pairs=32 track=false "pose.icp_schedule=$schedule" "$@"
done
