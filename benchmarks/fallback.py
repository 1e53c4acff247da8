"""What the FPFH fallback (``PoseConfig.fallback="fpfh"``, the default since session 27) costs
and changes, from a run of ``benchmarks/scan_suite.sh`` with ``ROCNET_METHODS="rocnet_alone
rocnet"`` (or more): per protocol, the pairs where the network's pose was not reliable (where
the fallback runs), the pairs whose pose it took, those it made right and wrong within
(5 deg, 0.05r), and the median seconds a pair of the network alone and with the fallback (the
same run, the same pairs) where it ran and where it did not. A suite of session 26, when
``rocnet`` was the network alone and ``rocnet_fallback`` the fallback without its gate, is read
as such.

    python benchmarks/fallback.py runs/scans/suite-v19-gate
"""

from __future__ import annotations

import argparse
import csv
from collections import defaultdict
from pathlib import Path

import numpy as np

from rocnet.evaluation import RELATIVE_RECALLS, within

DEG, DIST = RELATIVE_RECALLS[0]
PAIR = ("rocnet_alone", "rocnet")  # (the network alone, with the fallback)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("suite", type=Path, help="a scan_suite.sh output folder")
    args = ap.parse_args()
    print(
        "| set | pairs | not reliable (fallback ran) | its pose kept | right: alone / with "
        "fallback | made right / made wrong | s a pair where it ran: alone / with fallback "
        "| where it did not |"
    )
    print("|---|---:|---:|---:|---:|---:|---:|---:|")
    for path in sorted(args.suite.glob("*/pairs.csv")):
        pairs: dict[tuple[str, str], dict[str, dict]] = defaultdict(dict)
        with open(path) as f:
            for row in csv.DictReader(f):
                pairs[row["protocol"], row["pair"]][row["method"]] = row
        protocols = sorted({p for p, _ in pairs})
        for protocol in protocols:
            group = [m for (p, _), m in pairs.items() if p == protocol]
            a, h = ("rocnet", "rocnet_fallback") if "rocnet_fallback" in group[0] else PAIR
            group = [m for m in group if a in m and h in m]
            if not group:
                continue
            alone, helped = [m[a] for m in group], [m[h] for m in group]
            ran = np.array([r["reliable"] != "True" for r in alone])
            kept = sum(r["pose_source"] == "fpfh" for r in helped)
            right_a, right_f = within(alone, "", DEG, DIST), within(helped, "", DEG, DIST)
            secs = np.array(
                [
                    [float(a["seconds"]), float(h["seconds"])]
                    for a, h in zip(alone, helped, strict=True)
                ]
            )
            on = np.median(secs[ran], axis=0) if ran.any() else (np.nan, np.nan)
            off = np.median(secs[~ran], axis=0) if (~ran).any() else (np.nan, np.nan)
            print(
                f"| {path.parent.name}: {protocol} | {len(group)} | {int(ran.sum())} | {kept} | "
                f"{int(right_a.sum())} / {int(right_f.sum())} | "
                f"{int((right_f & ~right_a).sum())} / {int((right_a & ~right_f).sum())} | "
                f"{on[0]:.2f} / {on[1]:.2f} | {off[0]:.2f} / {off[1]:.2f} |"
            )


if __name__ == "__main__":
    main()
