"""How many of each method's misses are symmetric twins: from evaluator reports (``pairs.csv``
with ``sym_rot_err``), per protocol and method, the pairs right within (5 deg, 0.05r), those
right only up to the object's symmetry, and those wrong either way, with the plain rotation
error of the twins (a half-turn twin is 180 degrees off).

    python benchmarks/symmetry.py runs/scans/eval-sym-large [more report folders ...]
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from rocnet.evaluation import RELATIVE_RECALLS, within

DEG, DIST = RELATIVE_RECALLS[0]  # the recall's thresholds (degrees, share of the radius)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("reports", type=Path, nargs="+", help="folders holding pairs.csv")
    args = ap.parse_args()
    groups: dict[tuple[str, str, str], list[dict]] = defaultdict(list)
    for folder in args.reports:
        with open(folder / "pairs.csv") as f:
            for r in csv.DictReader(f):
                if r["sym_rot_err"]:  # real scans have no whole object
                    groups[folder.name, r["protocol"], r["method"]].append(r)
    print(
        "| report | protocol | method | pairs | right | right up to symmetry only | wrong "
        "| twins' plain R error, median (deg) |"
    )
    print("|---|---|---|---:|---:|---:|---:|---:|")
    for (report, protocol, method), rows in sorted(groups.items()):
        plain = within(rows, "", DEG, DIST)
        sym = within(rows, "sym_", DEG, DIST)
        twins = [
            float(r["rot_err"]) for r, p, s in zip(rows, plain, sym, strict=True) if s and not p
        ]
        median = f"{np.median(twins):.0f}" if twins else "-"
        print(
            f"| {report} | {protocol} | {method} | {len(rows)} | {sum(plain)} | {len(twins)} "
            f"| {len(rows) - sum(plain) - len(twins)} | {median} |"
        )


if __name__ == "__main__":
    main()
