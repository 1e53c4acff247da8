"""What making real scan pairs costs: ``datagen.shards.real_pair`` with each scan pair's overlap
measured once (the ``overlaps`` dict the evaluator and each datagen shard keep) against it
measured again for every pair made (no dict), on the same pairs.

    python benchmarks/real_pairs.py --source ../shared/data/bunny --pairs 32

Median seconds to make ``--pairs`` pairs of each real protocol, over ``--repeat`` runs.
"""

from __future__ import annotations

import argparse
import sys
from functools import partial
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from common import machine, median_time, print_table  # noqa: E402

from datagen.pairs import REAL_PROTOCOLS, ProtocolParams  # noqa: E402
from datagen.shards import real_pair  # noqa: E402
from datagen.sources import load_scans  # noqa: E402


def make(shapes, protocol: str, pairs: int, shared: bool) -> None:
    overlaps: dict | None = {} if shared else None
    for i in range(pairs):
        rng = np.random.default_rng([0, i])
        real_pair(shapes, i % len(shapes), rng, ProtocolParams(), protocol, overlaps)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--source", required=True, help="a scan folder with its .conf")
    p.add_argument("--pairs", type=int, default=32)
    p.add_argument("--repeat", type=int, default=3)
    args = p.parse_args()
    shapes, _ = load_scans(args.source)
    rows = []
    for protocol in REAL_PROTOCOLS:
        once, each = (
            median_time(partial(make, shapes, protocol, args.pairs, shared), args.repeat, 0)
            for shared in (True, False)
        )
        rows.append([protocol, len(shapes), args.pairs, f"{once:.2f}", f"{each:.2f}"])
    header = ["protocol", "scans", "pairs", "s, overlaps once", "s, overlaps every pair"]
    print_table(header, rows)
    print(f"\nMachine: {machine()}\n")


if __name__ == "__main__":
    main()
