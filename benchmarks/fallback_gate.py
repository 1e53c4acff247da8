"""How the FPFH fallback's gate (``PoseConfig.fallback_min_match_inliers``) was chosen: from
evaluator runs with ``--methods rocnet_alone rocnet pose.fallback_min_match_inliers=0`` (the
network's pose alone, and the fallback without its gate, on the same pairs), the pairs each
gate would register within (5 deg, 0.05r). A gate g keeps FPFH's pose where the ungated
fallback kept it (it fitted the clouds better) and at least g of FPFH's own matches fit it
(``fallback_match_inliers``); elsewhere the network's pose stands.

    for s in val-large-scans val-organic-scans val-organic-cut val-large-lowoverlap \\
             val-organic-lowoverlap; do
      rocnet evaluate --model rocnet/weights/rocnet-small.pt --methods rocnet_alone rocnet \\
        --data runs/scans/shards/$s max_pairs=128 track=false out=runs/scans/gate/$s \\
        pose.fallback_min_match_inliers=0
    done
    python benchmarks/fallback_gate.py runs/scans/gate/*

Add ``frame_deg=180`` to score the pairs in turned frames (docs/method.md, "The gate again, in
turned frames"). ``--compare A B`` also counts, over all the runs, the pairs right only at gate A
and those right only at gate B, with the two-sided sign test on them (the only pairs where the
two gates differ).
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np
from scipy.stats import binomtest

from rocnet.evaluation import RELATIVE_RECALLS, within

DEG, DIST = RELATIVE_RECALLS[0]
GATES = (0.0, 0.05, 0.08, 0.1, 0.12, 0.15, 0.2, 0.3)


def right_per_gate(path: Path, gates=GATES) -> tuple[int, int, int, np.ndarray]:
    """One run's pairs.csv -> (pairs, right with the network alone, pairs where the fallback
    ran, (len(gates), pairs) bool: each pair right with each gate)."""
    pairs: dict[str, dict[str, dict]] = defaultdict(dict)
    with open(path) as f:
        for row in csv.DictReader(f):
            pairs[row["pair"]][row["method"]] = row
    group = [m for m in pairs.values() if {"rocnet_alone", "rocnet"} <= set(m)]
    if not group:
        raise SystemExit(f"{path}: no pair with both rocnet_alone and rocnet rows")
    alone = within([m["rocnet_alone"] for m in group], "", DEG, DIST)
    ungated = within([m["rocnet"] for m in group], "", DEG, DIST)
    took = np.array([m["rocnet"]["pose_source"] == "fpfh" for m in group])
    share = np.array([float(m["rocnet"]["fallback_match_inliers"] or "nan") for m in group])
    ran = int(np.isfinite(share).sum())
    right = np.array([np.where(took & (share >= g), ungated, alone) for g in gates])
    return len(group), int(alone.sum()), ran, right


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("runs", type=Path, nargs="+", help="evaluator output folders")
    ap.add_argument("--compare", type=float, nargs=2, metavar=("A", "B"), help="two gates")
    args = ap.parse_args()
    gates = GATES if args.compare is None else (*GATES, *args.compare)
    print(
        "| set | pairs | network alone | fallback ran | "
        + " | ".join(f"gate {g:g}" for g in GATES)
        + " |"
    )
    print("|---|---:|---:|---:|" + "---:|" * len(GATES))
    total = np.zeros(len(GATES), int)
    total_alone = total_pairs = only_a = only_b = 0
    for run in args.runs:
        n, alone, ran, right = right_per_gate(run / "pairs.csv", gates)
        counts = right[: len(GATES)].sum(1)
        total += counts
        total_alone += alone
        total_pairs += n
        print(f"| {run.name} | {n} | {alone} | {ran} | " + " | ".join(map(str, counts)) + " |")
        if args.compare is not None:
            a, b = right[-2], right[-1]
            only_a, only_b = only_a + int((a & ~b).sum()), only_b + int((b & ~a).sum())
    print(f"| all | {total_pairs} | {total_alone} | | " + " | ".join(map(str, total)) + " |")
    if args.compare is not None:
        a, b = args.compare
        p = binomtest(only_a, only_a + only_b).pvalue if only_a + only_b else 1.0
        print(f"\nright only at gate {a:g}: {only_a}; only at gate {b:g}: {only_b}", end="")
        print(f"; sign test p = {p:.2f}")


if __name__ == "__main__":
    main()
