"""How many of each method's misses are symmetric twins: from evaluator reports (``pairs.csv``
with ``sym_rot_err``), per protocol, shape family and method, the pairs right within
(5 deg, 0.05r), those right only up to the object's symmetry, and those wrong either way, with
the plain rotation error of the twins (a half-turn twin is 180 degrees off) and the median
inlier ratio of the K_c matches (the evaluator's figure). The family is the generated shapes'
(``primitives``: names ``gen``, ``organic``: ``org``, datagen/shapes.py), ``-`` for dataset
shapes.

    python benchmarks/symmetry.py runs/scans/eval-sym-large [more report folders ...]
"""

from __future__ import annotations

import argparse
import csv
import re
from collections import defaultdict
from pathlib import Path

import numpy as np

from datagen.shapes import FAMILIES
from rocnet.evaluation import RELATIVE_RECALLS, within

DEG, DIST = RELATIVE_RECALLS[0]  # the recall's thresholds (degrees, share of the radius)
BY_PREFIX = {prefix: family for family, prefix in FAMILIES.items()}
NAME = re.compile(rf"({'|'.join(BY_PREFIX)})\d+_s\d+")  # a generated shape: gen07_s12


def shape_family(pair_id: str) -> str:
    """The generated family of a pair's shape, from the shape name in its id (``gen07_s12``
    or ``org07_s12``, whether first as in shard pairs or after the protocol as in generated
    ones), or ``-``."""
    names = (NAME.fullmatch(part) for part in pair_id.split(":"))
    return next((BY_PREFIX[m[1]] for m in names if m), "-")


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("reports", type=Path, nargs="+", help="folders holding pairs.csv")
    args = ap.parse_args()
    groups: dict[tuple[str, str, str, str], list[dict]] = defaultdict(list)
    for folder in args.reports:
        with open(folder / "pairs.csv") as f:
            for r in csv.DictReader(f):
                if r["sym_rot_err"]:  # real scans have no whole object
                    family = shape_family(r["pair"])
                    groups[folder.name, r["protocol"], family, r["method"]].append(r)
    print(
        "| report | protocol | family | method | pairs | right | right up to symmetry only "
        "| wrong | twins' plain R error, median (deg) | K_c inliers |"
    )
    print("|---|---|---|---|---:|---:|---:|---:|---:|---:|")
    for (report, protocol, family, method), rows in sorted(groups.items()):
        plain = within(rows, "", DEG, DIST)
        sym = within(rows, "sym_", DEG, DIST)
        twins = [
            float(r["rot_err"]) for r, p, s in zip(rows, plain, sym, strict=True) if s and not p
        ]
        median = f"{np.median(twins):.0f}" if twins else "-"
        kc = [float(r["kc_inlier_ratio"]) for r in rows if r["kc_inlier_ratio"]]
        print(
            f"| {report} | {protocol} | {family} | {method} | {len(rows)} | {sum(plain)} "
            f"| {len(twins)} | {len(rows) - sum(plain) - len(twins)} | {median} "
            f"| {f'{np.median(kc):.2f}' if kc else '-'} |"
        )


if __name__ == "__main__":
    main()
