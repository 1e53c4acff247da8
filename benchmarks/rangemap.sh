#!/usr/bin/env bash
# A second real object (docs/model-card.md, "A second real object: a face's range map"): one
# real range map of a face, MeshLab's sample face000.ply (85,849 points in millimetres, its
# camera in the header), as the pymeshlab wheel ships it in tests/sample_meshes/rangemaps. It is
# fetched from the package index into CACHE, never into the repository, and was never used in
# training or in any earlier choice. The folder source centres and scales it into the unit
# sphere; the synthetic protocols then make pairs of it: two disjoint samples each cut by its
# own plane to 70% with noise (low_overlap_independent, the issue's low-overlap protocol), and
# partial + noise. Real geometry and a real scanner's sampling and noise, but one view, so no
# real view change: that only a second scan could give.
#   bash benchmarks/rangemap.sh MODEL OUT_DIR [extra evaluate key=value ...]
# Writes OUT_DIR/default (MODEL's default pose, alone, with ICP, FPFH + RANSAC, + ICP) and
# OUT_DIR/ungated (alone and the fallback without its gate, for benchmarks/fallback_gate.py).
set -euo pipefail
model=$1 out=$2; shift 2
cache=${ROCNET_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/rocnet}/rangemap
export RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
face=$cache/face/face000.ply
if [ ! -f "$face" ]; then
  mkdir -p "$cache/wheel" "$cache/face"
  pip download --no-deps --quiet pymeshlab==2025.7.post1 -d "$cache/wheel"
  python - "$cache/wheel" "$face" <<'EOF'
import sys, zipfile
from pathlib import Path
wheel = next(Path(sys.argv[1]).glob("pymeshlab-*.whl"))
with zipfile.ZipFile(wheel) as z:
    name = next(n for n in z.namelist() if n.endswith("sample_meshes/rangemaps/face000.ply"))
    Path(sys.argv[2]).write_bytes(z.read(name))
EOF
fi
kv=(--data low_overlap_independent,partial_noise --source folder "$cache/face" pairs=64 track=false)
rocnet evaluate --model "$model" --out "$out/default" "${kv[@]}" \
  --methods rocnet rocnet_alone rocnet_icp fpfh_ransac fpfh_ransac_icp "$@"
rocnet evaluate --model "$model" --out "$out/ungated" "${kv[@]}" \
  --methods rocnet_alone rocnet pose.fallback_min_match_inliers=0 "$@"
