"""Calibrate what ``register()`` calls a success: thresholds on its fitness and on the share of
K_c matches that RANSAC kept, chosen on validation pairs so that a success is usually right.

    rocnet evaluate --model M --data VALIDATION_SHARDS --methods rocnet --out OUT track=false
    python benchmarks/success_thresholds.py OUT/pairs.csv [--min-precision 0.9]

"Right" is within (5 deg, 0.05 x the object's radius) of the true pose. For each pair of
thresholds it prints the precision (the share of successes that are right) and the recall (the
share of right poses called a success), and picks the pair with the highest recall among those
whose precision reaches --min-precision (ties: the lower thresholds).
"""

from __future__ import annotations

import argparse
import csv
import itertools

import numpy as np

FITNESS = (0.0, 0.2, 0.3, 0.4, 0.5, 0.6, 0.7)
MATCH_INLIERS = (0.0, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5)


def load(path: str, method: str) -> dict[str, np.ndarray]:
    with open(path, newline="") as f:
        rows = [r for r in csv.DictReader(f) if r["method"] == method and r["fitness"]]
    if not rows:
        raise SystemExit(f"{path}: no {method} rows with a fitness (run the evaluator first)")
    col = {
        k: np.array([float(r[k] or 0) for r in rows])
        for k in ("fitness", "match_inlier_ratio", "rot_err", "trans_err", "radius")
    }
    col["found"] = np.array([r["success"] == "True" for r in rows])
    col["right"] = col["found"] & (col["rot_err"] < 5) & (col["trans_err"] < 0.05 * col["radius"])
    return col


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("pairs_csv", nargs="+")
    ap.add_argument("--method", default="rocnet")
    ap.add_argument("--min-precision", type=float, default=0.9)
    args = ap.parse_args()
    parts = [load(p, args.method) for p in args.pairs_csv]
    col = {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
    right = col["right"]
    print(
        f"{len(right)} pairs, {right.sum()} right ({right.mean():.2f}) of which a pose was "
        f"found for {col['found'].sum()}\n"
    )
    print("| min_fitness | min_match_inliers | successes | precision | recall |")
    print("|---:|---:|---:|---:|---:|")
    best = None
    for f, m in itertools.product(FITNESS, MATCH_INLIERS):
        ok = col["found"] & (col["fitness"] >= f) & (col["match_inlier_ratio"] >= m)
        precision = (ok & right).sum() / max(ok.sum(), 1)
        recall = (ok & right).sum() / max(right.sum(), 1)
        print(f"| {f:.2f} | {m:.2f} | {ok.sum()} | {precision:.2f} | {recall:.2f} |")
        if precision >= args.min_precision and (best is None or recall > best[3]):
            best = (f, m, precision, recall)
    if best is None:
        print(f"\nno thresholds reach precision {args.min_precision}")
    else:
        print(
            f"\nchosen: min_fitness={best[0]:g} min_match_inliers={best[1]:g} "
            f"(precision {best[2]:.2f}, recall {best[3]:.2f})"
        )


if __name__ == "__main__":
    main()
