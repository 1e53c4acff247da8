"""Validation metrics against wall time for the training runs under a folder (one MLflow sqlite
db per run, as benchmarks/pretrained_candidates.sh writes them).

    python benchmarks/pretrained_curves.py runs/pretrained/candidates [--png curves.png]
"""

from __future__ import annotations

import argparse
import sqlite3
import sys
from pathlib import Path

COLUMNS = ("val_loss", "val_precision", "val_rot_err_median", "val_recall_5deg_0.05")


def curves(db: Path) -> list[dict]:
    """One row per validation: minutes since the run's first metric, step, and COLUMNS."""
    con = sqlite3.connect(db)
    rows = con.execute("SELECT key, value, timestamp, step FROM metrics").fetchall()
    con.close()
    if not rows:
        return []
    t0 = min(r[2] for r in rows)
    by_step: dict[int, dict] = {}
    for key, value, ts, step in rows:
        if key in COLUMNS:
            row = by_step.setdefault(step, {"step": step + 1, "minutes": 0.0})
            row[key] = value
            row["minutes"] = max(row["minutes"], (ts - t0) / 60000)
    return [by_step[s] for s in sorted(by_step)]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("root", type=Path)
    ap.add_argument("--png", type=Path)
    args = ap.parse_args()
    runs = {db.parent.name: curves(db) for db in sorted(args.root.glob("*/mlruns.db"))}
    if not runs:
        print(f"{args.root}: no */mlruns.db", file=sys.stderr)
        return 2
    print("| run | minutes | steps | " + " | ".join(COLUMNS) + " |")
    print("|---|---|---|" + "---|" * len(COLUMNS))
    for name, rows in runs.items():
        for r in rows:
            vals = " | ".join(f"{r.get(c, float('nan')):.3f}" for c in COLUMNS)
            print(f"| {name} | {r['minutes']:.1f} | {r['step']} | {vals} |")
    if args.png:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 3, figsize=(13, 3.6))
        for name, rows in runs.items():
            t = [r["minutes"] for r in rows]
            keys = ("val_loss", "val_precision", "val_rot_err_median")
            for ax, key in zip(axes, keys, strict=True):
                ax.plot(t, [r.get(key, float("nan")) for r in rows], marker="o", label=name)
                ax.set_title(key)
                ax.set_xlabel("minutes")
        axes[2].set_yscale("log")
        axes[0].legend()
        fig.tight_layout()
        fig.savefig(args.png, dpi=110)
        print(f"wrote {args.png}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
