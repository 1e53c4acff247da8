"""The screen's table (``benchmarks/screen.sh``): a row per screened model, a column per set,
with the pairs right within (5 deg, 0.05r), in brackets within (1 deg, 0.01r), and the median
inlier ratio of the K_c matches, then the totals. With two or more folders, the pairs only the
first model or only the other gets right within 5 degrees (a paired comparison: on the same
pairs, the difference is those pairs, not the totals' noise).

    python benchmarks/screen_table.py runs/scans/screen/v24 runs/scans/screen/candidate
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import numpy as np

from rocnet.evaluation import RELATIVE_RECALLS, within

SETS = ("organic-cut", "large-scans", "organic-scans", "large-lowoverlap")


def read(folder: Path) -> dict[str, list[dict]]:
    """Set -> its pairs.csv rows, in the pairs' order; a clear error for a missing set."""
    out = {}
    for s in SETS:
        path = folder / s / "pairs.csv"
        if not path.is_file():
            raise SystemExit(f"{path}: missing (run benchmarks/screen.sh first)")
        with open(path) as f:
            out[s] = sorted(csv.DictReader(f), key=lambda r: r["pair"])
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("screens", type=Path, nargs="+", help="OUT_DIR folders of screen.sh")
    args = ap.parse_args()
    runs = [read(folder) for folder in args.screens]
    (deg5, d5), (deg1, d1) = RELATIVE_RECALLS
    print(f"| model | {' | '.join(SETS)} | all |")
    print(f"|---|{'---:|' * (len(SETS) + 1)}")
    for folder, run in zip(args.screens, runs, strict=True):
        cells, n5, n1, n = [], 0, 0, 0
        for s in SETS:
            rows = run[s]
            r5, r1 = int(within(rows, "", deg5, d5).sum()), int(within(rows, "", deg1, d1).sum())
            kc = np.median([float(r["kc_inlier_ratio"]) for r in rows])
            cells.append(f"{r5} ({r1}), {kc:.3f}")
            n5, n1, n = n5 + r5, n1 + r1, n + len(rows)
        print(f"| {folder.name} | {' | '.join(cells)} | {n5} ({n1}) of {n} |")
    first = runs[0]
    for folder, run in zip(args.screens[1:], runs[1:], strict=True):
        only_first = only_other = 0
        for s in SETS:
            if [r["pair"] for r in run[s]] != [r["pair"] for r in first[s]]:
                raise SystemExit(f"{folder / s}: not the pairs of {args.screens[0] / s}")
            a, b = within(first[s], "", deg5, d5), within(run[s], "", deg5, d5)
            only_first, only_other = (
                only_first + int((a & ~b).sum()),
                only_other + int((b & ~a).sum()),
            )
        print(
            f"\n{folder.name} against {args.screens[0].name}, within 5 deg: right only with "
            f"{args.screens[0].name} {only_first}, only with {folder.name} {only_other}"
        )


if __name__ == "__main__":
    main()
