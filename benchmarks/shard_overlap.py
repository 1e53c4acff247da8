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
import sys
from collections import defaultdict

import numpy as np

from pipelines.eval_pairs import shard_pairs
from rocnet.evaluation import OVERLAP_BINS, bin_index, bin_label, true_overlap


def overlaps(spec: str, protocols: set[str] | None) -> dict[str, list[float]]:
    """{protocol: [overlap of each pair]} of one shard folder (or list). Degenerate pairs (a
    cloud under 2 points, no overlap to measure) are left out and counted on stderr."""
    pairs, _ = shard_pairs(spec, None)
    out: dict[str, list[float]] = defaultdict(list)
    degenerate = 0
    for pair in pairs:
        if protocols is None or pair.protocol in protocols:
            value = true_overlap(pair)
            if value is None:
                degenerate += 1
            else:
                out[pair.protocol].append(value)
    if degenerate:
        print(f"{spec}: {degenerate} pairs with a cloud under 2 points left out", file=sys.stderr)
    return dict(out)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("shards", nargs="+", help="shard folders (or URL lists)")
    ap.add_argument("--protocols", nargs="*", help="only these protocols (default: all)")
    args = ap.parse_args()
    edges = OVERLAP_BINS
    labels = [bin_label(edges, b) for b in range(len(edges) - 1)]
    print("| shards | protocol | " + " | ".join(labels) + " |")
    print("|---|---|" + "---:|" * len(labels))
    for spec in args.shards:
        for protocol, values in sorted(overlaps(spec, set(args.protocols or []) or None).items()):
            bins = [bin_index(v, edges) for v in values]
            counts = np.bincount(bins, minlength=len(labels))
            cells = [f"{c / len(values):.2f} ({c})" for c in counts]
            print(f"| {spec} | {protocol} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
