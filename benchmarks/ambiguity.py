"""Can the data tell a near miss from the truth? For each pair a model misses (outside 5 deg or
0.05 of the radius), Open3D's fitness of its pose and of the true pose on the same clouds, at
the evaluator's inlier distance (0.05 of the source's radius). Where the miss fits the target as
well as the truth or better, no method that scores poses by fit can prefer the truth.

Per set and bin of the rotation error: the misses, how many fit at least as well as the truth,
and both median fitnesses. One Markdown table.

    python benchmarks/ambiguity.py --val lowoverlap=runs/scans/shards/val-large-lowoverlap
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import open3d as o3d  # noqa: E402
from common import (  # noqa: E402
    add_checkpoint_and_val,
    checkpoint,
    machine,
    print_table,
)

from pipelines.eval_pairs import shard_pairs  # noqa: E402
from rocnet.evaluation import INLIER_RATIO, RELATIVE_RECALLS, evaluate_pair  # noqa: E402

BINS = (5.0, 10.0, 20.0, 45.0, 180.1)  # rotation error (degrees) of the misses


def fitness(src: np.ndarray, tgt: np.ndarray, transform: np.ndarray, distance: float) -> float:
    a, b = (
        o3d.geometry.PointCloud(o3d.utility.Vector3dVector(c.astype(float))) for c in (src, tgt)
    )
    reg = o3d.pipelines.registration
    return float(reg.evaluate_registration(a, b, distance, np.asarray(transform, float)).fitness)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_checkpoint_and_val(p, 256, model="rocnet/weights/rocnet-small.pt")
    args = p.parse_args()
    models = {"rocnet": checkpoint(args.model)}
    deg, dist = RELATIVE_RECALLS[0]
    table = []
    for set_name, shards in args.val:
        pairs = list(shard_pairs(shards, args.pairs)[0])
        misses = []  # (rotation error, fitness of the pose, fitness of the truth)
        for pair in pairs:
            row = evaluate_pair(pair, ("rocnet",), models)[0]
            if row["rot_err"] < deg and row["trans_err"] < dist * row["radius"]:
                continue
            at = INLIER_RATIO * row["radius"]
            pose = np.reshape(row["transform"], (4, 4))
            misses.append(
                (
                    row["rot_err"],
                    fitness(pair.src, pair.tgt, pose, at),
                    fitness(pair.src, pair.tgt, pair.pose, at),
                )
            )
        m = np.array(misses).reshape(-1, 3)
        for lo, hi in zip((0.0, *BINS[:-1]), BINS, strict=True):
            b = m[(m[:, 0] >= lo) & (m[:, 0] < hi)]
            if len(b):
                table.append(
                    [
                        set_name,
                        f"[{lo:g}, {min(hi, 180):g})",
                        f"{len(b)} of {len(pairs)}",
                        int((b[:, 1] >= b[:, 2]).sum()),
                        f"{np.median(b[:, 1]):.3f}",
                        f"{np.median(b[:, 2]):.3f}",
                    ]
                )
    print(f"model {args.model}; {machine()}\n")
    print_table(
        [
            "set",
            "R error (deg)",
            "misses",
            "fit as well as the truth",
            "fitness, pose",
            "fitness, truth",
        ],
        table,
    )


if __name__ == "__main__":
    main()
