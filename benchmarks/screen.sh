#!/usr/bin/env bash
# The screen a candidate passes before its promotion run (docs/method.md, "FPFH in the
# descriptor"): the network alone (`rocnet_alone`: no FPFH fallback, no ICP) on the first shard,
# 128 pairs, of four validation sets: cut views of unseen organic shapes, whole views of unseen
# primitive-built shapes, whole views of unseen organic shapes, and the low-overlap independent
# protocol on primitive-built shapes. PREFIX picks the sets: runs/scans/shards/val (the
# datagen-val-*.yaml sets, which chose the champion) or runs/scans/shards/heldout (their
# datagen-heldout-*.yaml twins, on which no model was chosen). Further KEY=VALUE arguments go to
# `rocnet evaluate`, e.g. frame_deg=180 (each pair seen in a turned frame, src out of its
# shape's own frame, as a user's scan is).
#   bash benchmarks/screen.sh MODEL OUT_DIR [PREFIX [KEY=VALUE ...]]
#   python benchmarks/screen_table.py OUT_DIR [OUT_DIR ...]
set -euo pipefail
model=$1 out=$2 prefix=${3:-runs/scans/shards/val}
shift $(($# < 3 ? $# : 3))
export RAY_USAGE_STATS_ENABLED=0 MLFLOW_DISABLE_TELEMETRY=true
for s in organic-cut large-scans organic-scans large-lowoverlap; do
  rocnet evaluate --model "$model" --methods rocnet_alone --data "$prefix-$s/shard-000000.tar" \
    --out "$out/$s" track=false "$@"
done
