"""How ``register()`` should cut a dense scan down to the network's points: its voxel grid
first (``voxel_ratio``, an even density) or a plain random subset (the scanner's density, as
in the training clouds), on dense virtual scans, the same pairs and network for both.

    python benchmarks/subsample.py --model rocnet/weights/rocnet-small.pt \\
        --csv runs/scans/subsample.csv data=virtual_scan,virtual_scan_low_overlap pairs=64 \\
        source.kind=generated source.family=organic source.count=64 source.seed=44000 \\
        source.points=98304 params.num_points=8192 params.turn_deg=90 seed=44001

The trailing words are ``rocnet evaluate``'s EvalConfig overrides (the pairs it would make);
``params.num_points`` is the returns per view, far more than the network's 1,024. Each pair is
registered twice by ``register()`` with the network alone (``fallback=none``): as it is, the
voxel grid then a random subset, and with ``voxel_ratio=0``, a random subset only. Prints, per
protocol and way: pairs within (5 deg, 0.05 r), the K_c inlier ratio and the median rotation error.
``--part K --parts P`` takes every P-th pair from the K-th (two processes on two cores, each
with its ``--csv``); ``--merge CSV ...`` then prints the table of all of them.
"""

from __future__ import annotations

import argparse
import csv
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from common import machine, print_table  # noqa: E402

from pipelines.eval_pairs import generated_pairs  # noqa: E402
from pipelines.evaluate import EvalConfig  # noqa: E402
from rocnet.config import PoseConfig, load_config  # noqa: E402
from rocnet.evaluation import inlier_ratio  # noqa: E402
from rocnet.geometry import object_radius  # noqa: E402
from rocnet.metrics import pair_errors  # noqa: E402
from rocnet.model import RoCNet  # noqa: E402
from rocnet.registration import register  # noqa: E402

WAYS = {"voxel grid, then random (register)": True, "random only": False}


def measure(model: RoCNet, pair, pose: PoseConfig, voxel_grid: bool) -> dict:
    """``register()`` with the network alone on the pair, its voxel grid on or off
    (``voxel_ratio`` 0: a random subset only) -> right, K_c inliers, rotation error."""
    voxel_ratio = pose.voxel_ratio if voxel_grid else 0.0
    r = register(pair.src, pair.tgt, model, pose, voxel_ratio=voxel_ratio)
    transform = r.transform if r.pose_found else np.eye(4)
    rot, trans = pair_errors(transform[None], pair.pose[None])
    return {
        "right": bool(rot[0] < 5 and trans[0] < 0.05 * object_radius(pair.src)),
        "kc_inlier_ratio": inlier_ratio(pair, np.stack([r.src_indices, r.tgt_indices], 1)),
        "rot_err": float(rot[0]),
    }


def summarise(records: list[dict]) -> None:
    table = []
    for protocol in dict.fromkeys(r["protocol"] for r in records):
        for way in WAYS:
            g = [r for r in records if r["protocol"] == protocol and r["way"] == way]
            table.append(
                [
                    protocol,
                    way,
                    f"{sum(r['right'] for r in g)} / {len(g)}",
                    f"{np.mean([r['kc_inlier_ratio'] for r in g]):.3f}",
                    f"{np.median([r['rot_err'] for r in g]):.2f}",
                ]
            )
    print_table(["protocol", "subsample", "right", "K_c inliers", "median R (deg)"], table)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", default="rocnet/weights/rocnet-small.pt", help="a checkpoint")
    p.add_argument("--csv", type=Path, help="also write each pair's measurements here")
    p.add_argument("--part", type=int, default=0)
    p.add_argument("--parts", type=int, default=1)
    p.add_argument("--merge", type=Path, nargs="+", help="print the table of these --csv files")
    p.add_argument("overrides", nargs="*", help="EvalConfig overrides: the pairs")
    args = p.parse_args()
    if args.merge:
        records = []
        for path in args.merge:
            with path.open() as f:
                for r in csv.DictReader(f):
                    right = r["right"] == "True"
                    records.append(
                        r
                        | {
                            "right": right,
                            "kc_inlier_ratio": float(r["kc_inlier_ratio"]),
                            "rot_err": float(r["rot_err"]),
                        }
                    )
        return summarise(records)
    torch.set_num_threads(1)
    model = RoCNet.from_checkpoint(args.model).eval()
    cfg = load_config(EvalConfig, None, args.overrides)
    pose = PoseConfig(fallback="none")
    records = []
    for i, pair in enumerate(generated_pairs(cfg)[0]):
        if i % args.parts != args.part:
            continue
        for way, grid in WAYS.items():
            row = measure(model, pair, pose, grid)
            records.append({"pair": pair.id, "protocol": pair.protocol, "way": way, **row})
        print(f"pair {i}", file=sys.stderr, flush=True)
    summarise(records)
    print(f"\nMachine: {machine()}; model {args.model}\n")
    if args.csv:
        args.csv.parent.mkdir(parents=True, exist_ok=True)
        with args.csv.open("w", newline="") as f:
            writer = csv.DictWriter(f, fieldnames=list(records[0]))
            writer.writeheader()
            writer.writerows(records)


if __name__ == "__main__":
    main()
