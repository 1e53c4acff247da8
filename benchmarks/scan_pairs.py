"""What making virtual-scan pairs costs, whole (``virtual_scan``) and cut by a plane each
(``virtual_scan_low_overlap``), beside the low-overlap protocol of whole shapes, and what the
cut views share: one pair at a time on generated organic shapes (``source.points: 16384``).

    python benchmarks/scan_pairs.py [--shapes 24] [--num-points 1024]

Median milliseconds per pair, and the median (10th, 90th percentile) of the recorded overlap.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from common import machine, print_table  # noqa: E402

from datagen.pairs import ProtocolParams, make_pair  # noqa: E402
from datagen.shapes import NUM_CATEGORIES, make_shape  # noqa: E402

PROTOCOLS = ("low_overlap_independent", "virtual_scan", "virtual_scan_low_overlap")


def spread(values: list[float]) -> str:
    if not values:
        return "-"
    lo, mid, hi = np.percentile(values, [10, 50, 90])
    return f"{mid:.2f} ({lo:.2f} to {hi:.2f})"


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--shapes", type=int, default=24)
    p.add_argument("--num-points", type=int, default=1024)
    args = p.parse_args()
    shapes = [make_shape(i % NUM_CATEGORIES, 900 + i, 16384, "organic") for i in range(args.shapes)]
    params = ProtocolParams(num_points=args.num_points)
    print(f"Machine: {machine()}\n")
    print(f"{args.shapes} organic shapes, {args.num_points} points per cloud, one pair each:\n")
    rows = []
    for protocol in PROTOCOLS:
        times, overlap, kept, matches = [], [], [], []
        for i, shape in enumerate(shapes):
            t = time.perf_counter()
            pair = make_pair(shape.points, protocol, np.random.default_rng([1, i]), params)
            times.append(time.perf_counter() - t)
            matches.append(len(pair.corr))
            if "overlap" in pair.meta:
                overlap.append(pair.meta["overlap"])
            if "kept_overlap" in pair.meta:
                kept.append(pair.meta["kept_overlap"])
        rows.append(
            [
                protocol,
                f"{1000 * statistics.median(times):.0f}",
                spread(overlap),
                spread(kept),
                f"{statistics.median(matches):.0f}",
            ]
        )
    header = ["protocol", "ms per pair", "views' overlap", "kept overlap", "true matches"]
    print_table(header, rows)


if __name__ == "__main__":
    main()
