"""Recall (5 deg, 0.05r) by the pairs' overlap, all protocols of a report together, for one or
more `rocnet evaluate` report folders side by side: the evaluator's own "Recall by overlap"
(`rocnet.evaluation.recall_by_overlap`) with its protocols merged, so that two shape families
(or a synthetic set and a real one) are compared at the same overlap.

    python benchmarks/overlap_table.py runs/scans/parts31/organic runs/scans/parts31/composite \\
        --names organic composite

Each folder's ``pairs.csv`` must have the ``overlap`` column (session 30 on). Prints one
Markdown table per folder, "recall (pairs)" in each cell.
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from rocnet.evaluation import recall_by_overlap
from rocnet.report import binned_table


def merged_rows(folder: Path) -> list[dict]:
    """``pairs.csv`` rows with every protocol as one ("all") and the overlap as a number."""
    path = folder / "pairs.csv"
    if not path.is_file():
        raise SystemExit(f"{path}: no pairs.csv (a `rocnet evaluate` report folder?)")
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if any(not r.get("overlap") for r in rows):
        raise SystemExit(f"{path}: no overlap column (made before session 30?)")
    return [r | {"protocol": "all", "overlap": float(r["overlap"])} for r in rows]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--names", nargs="*", help="a name per folder (default: the folder's)")
    args = ap.parse_args()
    names = args.names or [f.name for f in args.folders]
    if len(names) != len(args.folders):
        raise SystemExit("--names: one per folder")
    for name, folder in zip(names, args.folders, strict=True):
        binned = recall_by_overlap(merged_rows(folder))
        print(f"**{name}** ({folder})\n\n{binned_table(binned['all'])}\n")


if __name__ == "__main__":
    main()
