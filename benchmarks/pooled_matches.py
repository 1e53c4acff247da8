"""Would FPFH's matches help the network's RANSAC? For each validation pair: the network once
(src as given), its K_c matches (``select_matches``), and FPFH's mutual nearest feature matches
on the same clouds (``rocnet.fpfh.feature_neighbours``, the fallback's features), the ``--fpfh``
best of them by the ratio of the nearest to the second-nearest feature distance. RANSAC
(``ransac_with``, the default pose) then runs on the K_c matches alone and on both pooled, each
pose refit on the network's candidates (``refine_with``), as the first network pass of
``register`` does. Per set: the pairs within (5 deg, 0.05r) each way, the pairs only one gets,
and the median count of true matches (within the inlier threshold under the true pose) among
each kind.

    python benchmarks/pooled_matches.py --model rocnet/weights/rocnet-small.pt \\
        --val cut=runs/scans/shards/val-organic-cut/shard-000000.tar --pairs 128 [--fpfh 256]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from common import (  # noqa: E402
    add_checkpoint_and_val,
    checkpoint,
    machine,
    print_table,
    val_batches,
)
from support_signal import right  # noqa: E402

from pipelines.validation import inputs  # noqa: E402
from rocnet.config import PoseConfig  # noqa: E402
from rocnet.fpfh import BaselineParams, feature_neighbours, featured  # noqa: E402
from rocnet.geometry import apply_transform  # noqa: E402
from rocnet.model import RoCNet  # noqa: E402
from rocnet.ransac import ransac_with, refine_with  # noqa: E402
from rocnet.registration import candidates_of, select_matches  # noqa: E402


def fpfh_matches(src: np.ndarray, tgt: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """FPFH's mutual nearest feature matches, the ``count`` of lowest distance ratio first."""
    _, _, fa, fb = featured(src, tgt, BaselineParams())
    near, dist, mutual = feature_neighbours(fa, fb, k=2)
    ratio = dist[mutual, 0] / np.maximum(dist[mutual, 1], 1e-12)
    rows = mutual[np.argsort(ratio, kind="stable")][:count]
    return rows, near[rows, 0]


def pooled(batch, model: RoCNet, pose: PoseConfig, count: int) -> list[int]:
    """One normalised pair -> [true K_c matches, true FPFH matches, right alone, right pooled]."""
    given = inputs(batch, torch.device("cpu"))
    with torch.inference_mode():
        log_assignment = model(**given)["log_assignment"]
    src, tgt, truth = (batch[k][0].numpy().astype(np.float64) for k in ("src", "tgt", "pose"))
    rows, cols, _ = select_matches(log_assignment, pose.top_k)
    candidates = candidates_of(log_assignment, pose.candidates)
    f_rows, f_cols = fpfh_matches(src, tgt, count)

    def true(r: np.ndarray, c: np.ndarray) -> int:
        moved = apply_transform(src[r], truth)
        return int((np.linalg.norm(moved - tgt[c], axis=1) < pose.inlier_threshold).sum())

    out = [true(rows, cols), true(f_rows, f_cols)]
    for r, c in ((rows, cols), (np.concatenate([rows, f_rows]), np.concatenate([cols, f_cols]))):
        est = ransac_with(src[r], tgt[c], pose)
        found = est.success and right(refine_with(src, tgt, candidates, est.transform, pose), truth)
        out.append(int(found))
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_checkpoint_and_val(p, 128)
    p.add_argument("--fpfh", type=int, default=256, help="FPFH matches pooled, at most")
    args = p.parse_args()
    model = checkpoint(args.model)
    pose, table = PoseConfig(), []
    for name, shards in args.val:
        a = np.array([pooled(b, model, pose, args.fpfh) for b in val_batches(shards, args.pairs)])
        table.append(
            [
                name,
                len(a),
                int(a[:, 2].sum()),
                int(a[:, 3].sum()),
                f"{int((a[:, 3] > a[:, 2]).sum())} / {int((a[:, 2] > a[:, 3]).sum())}",
                f"{np.median(a[:, 0]):.0f} / {np.median(a[:, 1]):.0f}",
            ]
        )
        print(" ".join(map(str, table[-1])), flush=True)
    print(f"\nMachine: {machine()}; model {args.model}; up to {args.fpfh} FPFH matches\n")
    header = ["set", "pairs", "K_c matches alone", "pooled with FPFH's"]
    header += ["right only pooled / only alone", "true matches, K_c / FPFH (median)"]
    print_table(header, table)


if __name__ == "__main__":
    main()
