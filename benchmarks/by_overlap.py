"""Recall by overlap, and by overlap and rotation together: where a model stops registering.

    python benchmarks/by_overlap.py EVAL_DIR SHARDS [SHARDS ...] [--bins 0 0.4 0.5 ...]

EVAL_DIR is a `rocnet evaluate` report folder (its pairs.csv) made on SHARDS. A pair's overlap
is the usual one (as 3DMatch's): under the true pose, the share of each cloud's points within
``--radius`` of the other cloud (unit sphere; 0.1 is about 1.5 point spacings at 1,024
points), the mean of the two. The same measure serves every protocol. For each protocol and
method: the pairs within (5 deg, 0.05 r) per overlap bin, then per coarse overlap bin and the
evaluator's rotation bins (its report has rotation alone: "Recall by the true rotation").

Validation shards only: never the Bunny. Prints markdown for docs/model-card.md.
"""

from __future__ import annotations

import argparse
import csv
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from common import print_table  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from rocnet.data import reader, shard_urls  # noqa: E402
from rocnet.evaluation import RELATIVE_RECALLS, ROTATION_BINS, bin_index, within  # noqa: E402
from rocnet.geometry import apply_transform  # noqa: E402


def overlaps(shards: list[str], radius: float) -> dict[tuple[str, int], float]:
    """(shape, seed) -> the pair's overlap at ``radius`` under its true pose."""
    out = {}
    for batch in reader(shard_urls(",".join(shards))[0], normalize=True):
        src, tgt, pose = (batch[k][0].numpy().astype(np.float64) for k in ("src", "tgt", "pose"))
        moved = apply_transform(src, pose)
        near_src = cKDTree(tgt).query(moved, distance_upper_bound=radius)[0] < radius
        near_tgt = cKDTree(moved).query(tgt, distance_upper_bound=radius)[0] < radius
        meta = batch["meta"][0]
        out[(meta["shape"], int(meta["seed"]))] = 0.5 * (near_src.mean() + near_tgt.mean())
    return out


def cell(rows: list[dict]) -> str:
    """'right / pairs' within (5 deg, 0.05 r), or '-' for no pairs."""
    return f"{int(within(rows, '', *RELATIVE_RECALLS[0]).sum())} / {len(rows)}" if rows else "-"


def labels(edges, unit: str = "") -> list[str]:
    """Bin names; an overlap bin's upper edge above 1 (to hold 1 itself) is named 1."""
    pairs = zip(edges[:-1], edges[1:], strict=True)
    return [f"{lo:g} to {hi if unit else min(hi, 1):g}{unit}" for lo, hi in pairs]


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("eval_dir", type=Path)
    p.add_argument("shards", nargs="+")
    p.add_argument("--radius", type=float, default=0.1)
    p.add_argument("--bins", type=float, nargs="+", default=[0, 0.4, 0.5, 0.6, 0.7, 0.8, 1.01])
    p.add_argument("--coarse", type=float, nargs="+", default=[0, 0.6, 0.8, 1.01])
    args = p.parse_args()
    share = overlaps(args.shards, args.radius)
    by_bin = defaultdict(list)  # (protocol, method, overlap bin) -> rows
    by_both = defaultdict(list)  # (protocol, method, coarse overlap bin, rotation bin) -> rows
    with open(args.eval_dir / "pairs.csv") as f:
        for r in csv.DictReader(f):
            shape, seed = r["pair"].split(":")[:2]
            if (shape, int(seed)) not in share:
                raise SystemExit(
                    f"by_overlap: pair {r['pair']} of {args.eval_dir} is not in SHARDS"
                )
            overlap, key = share[shape, int(seed)], (r["protocol"], r["method"])
            by_bin[(*key, bin_index(overlap, args.bins))].append(r)
            turn = bin_index(float(r["true_rot_deg"]), ROTATION_BINS)
            by_both[(*key, bin_index(overlap, args.coarse), turn)].append(r)
    for protocol in sorted({k[0] for k in by_bin}):
        methods = sorted({k[1] for k in by_bin if k[0] == protocol})
        print(f"**{protocol}**, pairs within (5 deg, 0.05 r), by overlap\n")
        rows = [
            [m, *(cell(by_bin[protocol, m, b]) for b in range(len(args.bins) - 1))] for m in methods
        ]
        print_table(["method", *labels(args.bins)], rows)
        print(f"\n**{protocol}**, by overlap and true rotation\n")
        rows = [
            [
                m,
                f"overlap {lab}",
                *(cell(by_both[protocol, m, o, t]) for t in range(len(ROTATION_BINS) - 1)),
            ]
            for m in methods
            for o, lab in enumerate(labels(args.coarse))
        ]
        print_table(["method", "overlap", *labels(ROTATION_BINS, " deg")], rows)
        print()


if __name__ == "__main__":
    main()
