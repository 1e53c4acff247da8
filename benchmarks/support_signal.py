"""Where the network's first pass misses, could a better ranking of poses have found the truth?
For each validation pair: the network once (src as given), the default pose from its assignment
(``pose_from_assignment``), then, on the pairs it gets wrong (outside 5 deg, 0.05r), the support
of the true pose against the chosen one by the two rankings ``PoseConfig.ransac_score`` offers:
the inliers among the K_c matches, and the src points with any of their 4 most likely partners
within the inlier threshold (``rocnet.ransac.candidate_support``). Where the chosen pose has the
more support, no ranking by that measure can pick the truth: the assignment itself is wrong.
Then, on the same missed pairs, the network once more on src turned by the true rotation and
``--off`` degrees (15) more about a random axis, centred on its centroid again as every training
cloud is: whether it misses for the rotation between the clouds or for the views themselves.

    python benchmarks/support_signal.py --model rocnet/weights/rocnet-small.pt \\
        --val cut=runs/scans/shards/val-organic-cut/shard-000000.tar --pairs 128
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
from scipy.spatial.transform import Rotation  # noqa: E402

from pipelines.validation import inputs  # noqa: E402
from rocnet.config import PoseConfig  # noqa: E402
from rocnet.geometry import apply_transform  # noqa: E402
from rocnet.metrics import pair_errors  # noqa: E402
from rocnet.model import RoCNet  # noqa: E402
from rocnet.ransac import candidate_support  # noqa: E402
from rocnet.registration import candidates_of, pose_from_assignment  # noqa: E402


def network_pose(batch, model: RoCNet, pose: PoseConfig, start: np.ndarray):
    """The network on src moved by ``start`` (4, 4) and tgt -> (its assignment, the K_c rows
    and columns, the pose found for the unmoved src)."""
    given = inputs(batch, torch.device("cpu"))
    turn = torch.as_tensor(start[:3, :3].T, dtype=given["src"].dtype)
    given["src"] = given["src"] @ turn + torch.as_tensor(start[:3, 3], dtype=turn.dtype)
    given["src_normals"] = given["src_normals"] @ turn
    with torch.inference_mode():
        log_assignment = model(**given)["log_assignment"]
    src = given["src"][0].numpy().astype(np.float64)
    tgt = batch["tgt"][0].numpy().astype(np.float64)
    rows, cols, _, est = pose_from_assignment(log_assignment, src, tgt, pose)
    return log_assignment, rows, cols, est.transform @ start


def right(transform: np.ndarray, truth: np.ndarray) -> bool:
    rot, trans = pair_errors(transform[None], truth[None])
    return bool(rot[0] < 5.0 and trans[0] < 0.05)


def supports(
    batch, model: RoCNet, pose: PoseConfig, rng, off_deg: float
) -> tuple[bool, int, int, int, int, bool]:
    """One normalised pair -> (the first pass is right, K_c inliers of the truth, of the chosen
    pose, candidate support of the truth, of the chosen pose, right from a start ``off_deg``
    off the truth (only where the first pass missed; else True))."""
    src, tgt, truth = (batch[k][0].numpy().astype(np.float64) for k in ("src", "tgt", "pose"))
    log_assignment, rows, cols, chosen = network_pose(batch, model, pose, np.eye(4))
    partners = tgt[candidates_of(log_assignment, pose.candidates)]
    thr = pose.inlier_threshold

    def kc(t: np.ndarray) -> int:
        return int((np.linalg.norm(apply_transform(src[rows], t) - tgt[cols], axis=1) < thr).sum())

    def cand(t: np.ndarray) -> int:
        return candidate_support(src, partners, t, thr)

    first = right(chosen, truth)
    near = True
    if not first:
        off = np.eye(4)
        off[:3, :3] = Rotation.from_rotvec(np.radians(off_deg) * unit(rng)).as_matrix()
        start = np.eye(4)  # the truth's rotation, turned; src centred again, as in training
        start[:3, :3] = off[:3, :3] @ truth[:3, :3]
        start[:3, 3] = -start[:3, :3] @ src.mean(0)
        near = right(network_pose(batch, model, pose, start)[3], truth)
    return first, kc(truth), kc(chosen), cand(truth), cand(chosen), near


def unit(rng) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_checkpoint_and_val(p, 128)
    p.add_argument("--off", type=float, default=15.0, help="degrees off the truth of the start")
    args = p.parse_args()
    model = checkpoint(args.model)
    pose, table, rng = PoseConfig(), [], np.random.default_rng(0)
    for name, shards in args.val:
        a = np.array(
            [supports(b, model, pose, rng, args.off) for b in val_batches(shards, args.pairs)]
        )
        miss = a[a[:, 0] == 0]
        table.append(
            [
                name,
                len(a),
                len(a) - len(miss),
                len(miss),
                int((miss[:, 1] > miss[:, 2]).sum()),
                int((miss[:, 3] > miss[:, 4]).sum()),
                f"{np.median(miss[:, 1]):.0f} / {np.median(miss[:, 2]):.0f}",
                f"{np.median(miss[:, 3]):.0f} / {np.median(miss[:, 4]):.0f}",
                int(miss[:, 5].sum()),
            ]
        )
        print(" ".join(map(str, table[-1])), flush=True)
    print(f"\nMachine: {machine()}; model {args.model}\n")
    header = ["set", "pairs", "first pass right", "missed", "truth has more K_c inliers"]
    header += ["truth has more candidate support", "K_c inliers, truth / chosen (median)"]
    header += [
        "candidate support, truth / chosen (median)",
        f"right from {args.off:g} deg off the truth",
    ]
    print_table(header, table)


if __name__ == "__main__":
    main()
