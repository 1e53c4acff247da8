"""How the pairs of shard folders spread over overlap: for each folder and protocol, the share of
its pairs in each of the evaluator's overlap bins (``rocnet.evaluation.OVERLAP_BINS``), the
overlap measured as the evaluator measures it (``geometry.scan_overlap`` of the source under the
true pose and the target), so a training set is compared with the validation bins it is scored
on.

    python benchmarks/shard_overlap.py runs/scans/shards/v24-primitives-hard-1024 \\
        runs/scans/shards/val-large-scans [--protocols virtual_scan virtual_scan_low_overlap]

Prints one Markdown table, "share (pairs)" in each cell.
"""

from __future__ import annotations

import argparse
from collections import defaultdict

import numpy as np

from pipelines.eval_pairs import shard_pairs
from rocnet.evaluation import OVERLAP_BINS
from rocnet.geometry import apply_transform, scan_overlap


def overlaps(spec: str, protocols: set[str] | None) -> dict[str, list[float]]:
    """{protocol: [overlap of each pair]} of one shard folder (or list)."""
    pairs, _ = shard_pairs(spec, None)
    out: dict[str, list[float]] = defaultdict(list)
    for pair in pairs:
        if protocols is None or pair.protocol in protocols:
            out[pair.protocol].append(scan_overlap(apply_transform(pair.src, pair.pose), pair.tgt))
    return dict(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("shards", nargs="+", help="shard folders (or URL lists)")
    ap.add_argument("--protocols", nargs="*", help="only these protocols (default: all)")
    args = ap.parse_args()
    edges = OVERLAP_BINS
    labels = [f"[{lo:g}, {hi:g})" for lo, hi in zip(edges[:-2], edges[1:-1], strict=True)]
    labels.append(f"[{edges[-2]:g}, {edges[-1]:g}]")
    print("| shards | protocol | " + " | ".join(labels) + " |")
    print("|---|---|" + "---:|" * len(labels))
    for spec in args.shards:
        for protocol, values in sorted(overlaps(spec, set(args.protocols or []) or None).items()):
            bins = np.clip(np.searchsorted(edges, values, side="right") - 1, 0, len(labels) - 1)
            counts = np.bincount(bins, minlength=len(labels))
            cells = [f"{c / len(values):.2f} ({c})" for c in counts]
            print(f"| {spec} | {protocol} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
