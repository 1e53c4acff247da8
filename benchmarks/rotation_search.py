"""The rotation search's rules, side by side from one run: ``rotation_margin`` and
``rotation_gate`` (``PoseConfig``) on the same validation pairs.

    python benchmarks/rotation_search.py --val organic=runs/scans/shards/val-organic-scans \
        --pairs 96 --csv runs/scans/rotation-search.csv

For each pair, once: ``register()``'s default passes on src as given, the search's 23 trial
orientations and the later passes of the best of them (``rocnet.registration``'s own
``passes_from`` and ``searched_passes``, one thread). Each rule is then the library's own
decision (``search_wanted`` and ``search_keeps``) applied to those passes, so every rule is
scored on the same matches and RANSAC draws. Per set and rule: the pairs within (5 deg,
0.05 r) in all, within and beyond 60 degrees of true rotation, the share of pairs searched,
and the mean seconds a pair (the plain passes, plus the search where it ran). Validation
shards only: never the Bunny.
"""

from __future__ import annotations

import argparse
import csv
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from common import (  # noqa: E402
    add_checkpoint_and_val,
    checkpoint,
    machine,
    print_table,
)

from pipelines.eval_pairs import shard_pairs  # noqa: E402
from rocnet.config import PoseConfig  # noqa: E402
from rocnet.geometry import compose, object_radius, rotation_angle_deg  # noqa: E402
from rocnet.metrics import pair_errors  # noqa: E402
from rocnet.model import RoCNet  # noqa: E402
from rocnet.registration import (  # noqa: E402
    match_and_pose,
    network_inputs,
    passes_from,
    search_keeps,
    search_wanted,
    searched_passes,
)


def right(transform: np.ndarray, pair, radius: float) -> tuple[bool, float]:
    rot, trans = pair_errors(transform[None], pair.pose[None])
    return bool(rot[0] < 5 and trans[0] < 0.05 * radius), float(rot[0])


def measure(model: RoCNet, pair, pose: PoseConfig) -> dict:
    """Both sides of the search on one pair, in the input frames."""
    timings = {"network": 0.0, "pose": 0.0}
    t = time.perf_counter()
    prep, _, _ = network_inputs(pair.src, pair.tgt, model.config, pose)
    first = match_and_pose(model, prep, np.eye(4), pose, timings)
    best, _ = passes_from(model, prep, first, pose, timings)
    plain_s = time.perf_counter() - t
    t = time.perf_counter()
    found = searched_passes(model, prep, first, pose, timings)
    turned = found[0] if found is not None else None
    search_s = time.perf_counter() - t
    back = np.linalg.inv(prep.to_tgt)
    radius = object_radius(pair.src)
    ok, rot = right(compose(back, best.transform, prep.to_src), pair, radius)
    row = {
        "pair": pair.id,
        "true_rot_deg": float(rotation_angle_deg(pair.pose[:3, :3])),
        "plain_right": ok,
        "plain_rot_err": rot,
        "plain_inliers": best.estimate.inlier_count,
        "plain_share": best.inlier_share,
        "plain_s": plain_s,
        "search_s": search_s,
        "tried": turned is not None,
        "best": best,
        "turned": turned,
    }
    if turned is not None:
        ok, rot = right(compose(back, turned.transform, prep.to_src), pair, radius)
        row |= {"turned_right": ok, "turned_rot_err": rot}
        row["turned_inliers"] = turned.estimate.inlier_count
    return row


def chosen_right(row: dict, pose: PoseConfig) -> tuple[bool, bool]:
    """-> (the rule's pose is right, the rule ran the search)."""
    searched = pose.rotation_search and search_wanted(row["best"], pose)
    if searched and row["tried"] and search_keeps(row["best"], row["turned"], pose):
        return row["turned_right"], True
    return row["plain_right"], searched


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_checkpoint_and_val(p, 96, model="rocnet/weights/rocnet-small.pt")
    p.add_argument("--skip", type=int, default=0, help="pairs of each set passed over first")
    p.add_argument("--margins", type=float, nargs="+", default=[1.0, 1.5, 2.0])
    p.add_argument("--gates", type=float, nargs="+", default=[1.0, 0.5, 0.4, 0.3, 0.2])
    p.add_argument("--csv", type=Path, help="also write each pair's measurements here")
    args = p.parse_args()
    model = checkpoint(args.model)
    rules = [("no search", PoseConfig())] + [
        (
            f"margin {m:g}, gate {g:g}",
            PoseConfig(rotation_search=True, rotation_margin=m, rotation_gate=g),
        )
        for m in args.margins
        for g in args.gates
    ]
    table, records = [], []
    for set_name, shards in args.val:
        pairs = list(shard_pairs(shards, args.skip + args.pairs)[0])[args.skip :]
        rows = []
        for i, pair in enumerate(pairs):
            rows.append(measure(model, pair, PoseConfig()))
            print(f"{set_name} {i + 1}/{len(pairs)}", file=sys.stderr, flush=True)
        for name, pose in rules:
            got = [chosen_right(r, pose) for r in rows]
            near = [ok for (ok, _), r in zip(got, rows, strict=True) if r["true_rot_deg"] < 60]
            far = [ok for (ok, _), r in zip(got, rows, strict=True) if r["true_rot_deg"] >= 60]
            seconds = [
                r["plain_s"] + (r["search_s"] if s else 0.0)
                for (_, s), r in zip(got, rows, strict=True)
            ]
            table.append(
                [
                    set_name,
                    name,
                    f"{sum(ok for ok, _ in got)} / {len(rows)}",
                    f"{sum(near)} / {len(near)}",
                    f"{sum(far)} / {len(far)}",
                    f"{np.mean([s for _, s in got]):.2f}",
                    f"{np.mean(seconds):.2f}",
                ]
            )
        records += [
            {"set": set_name, **{k: v for k, v in r.items() if k not in ("best", "turned")}}
            for r in rows
        ]
    header = ["set", "rule", "right", "under 60 deg", "60 deg and more", "searched", "s a pair"]
    print_table(header, table)
    print(f"\nMachine: {machine()}; model {args.model}\n")
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        keys = sorted({k for r in records for k in r})
        with args.csv.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=keys)
            writer.writeheader()
            writer.writerows(records)


if __name__ == "__main__":
    main()
