"""Recall (5 deg, 0.05r) by the pairs' true rotation, for an evaluator run made before the
evaluator recorded ``true_rot_deg`` (its report now has this table itself). The pairs are made
again from the run's own settings (they are seeded), so each row of its ``pairs.csv`` gets
its pair's angle.

    python benchmarks/true_rotations.py runs/scans/suite-v4/bunny \\
        data=real source.kind=scans source.path=../shared/data/bunny pairs=32
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

from pipelines.eval_pairs import test_pairs
from pipelines.evaluate import EvalConfig
from rocnet.config import load_config
from rocnet.evaluation import recall_by_rotation
from rocnet.geometry import rotation_angle_deg
from rocnet.report import binned_table


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("run", help="an evaluator output folder (with pairs.csv)")
    p.add_argument("overrides", nargs="*", help="the run's EvalConfig key=value settings")
    args = p.parse_args()
    cfg = load_config(EvalConfig, None, args.overrides)
    pairs, _, _ = test_pairs(cfg)
    angle = {q.id: float(rotation_angle_deg(q.pose[:3, :3])) for q in pairs}
    with open(Path(args.run) / "pairs.csv") as f:
        rows = list(csv.DictReader(f))
    missing = sorted({r["pair"] for r in rows} - set(angle))
    if missing:
        raise SystemExit(f"{len(missing)} pairs of {args.run} are not made by these settings")
    for r in rows:
        r.update(true_rot_deg=angle[r["pair"]], rot_err=float(r["rot_err"]))
        r.update(trans_err=float(r["trans_err"]), radius=float(r["radius"]))
    for protocol, methods in recall_by_rotation(rows).items():
        print(f"**{protocol}** ({args.run})\n\n{binned_table(methods, ' deg')}\n")


if __name__ == "__main__":
    main()
