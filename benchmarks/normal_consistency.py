"""How view-invariant is what the attention sees of the PCA normals (eq. 1)?

    python benchmarks/normal_consistency.py SHARDS [SHARDS ...] [--radii 0.1 0.2 0.3]

1. Per point, at each radius: for each true match (i, j) of a pair, the angle between the source
   normal carried by the true rotation and the target normal; "sign flipped" counts those over
   90 degrees (eq. (1) chose opposite signs in the two views).
2. Per pair of points, at r = 0.3: the network never sees a normal, only the angles theta_ab
   between the normals of two points of one cloud (eq. 2). For random pairs of true matches
   (a, b), |theta_src(a, b) - theta_tgt(a', b')|: eq. (1)'s signed angle, the unsigned angle
   min(theta, pi - theta) (``normal_angle: unsigned``), and signs made consistent within each
   cloud by Open3D's tangent-plane propagation (a global flip leaves the angles unchanged).

Validation shards only: never the Bunny. Prints markdown for docs/method.md.
"""

from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import open3d as o3d  # noqa: E402
from common import machine, print_table  # noqa: E402

from rocnet.config import ModelConfig  # noqa: E402
from rocnet.data import reader, shard_urls  # noqa: E402
from rocnet.normals import estimate_normals  # noqa: E402

PAPER_RADIUS = ModelConfig().normal_radius  # r = 0.3, what the pairwise angles are measured at


def propagated(points: np.ndarray, normals: np.ndarray, k: int = 16) -> np.ndarray:
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
    cloud.normals = o3d.utility.Vector3dVector(normals.astype(np.float64))
    cloud.orient_normals_consistent_tangent_plane(k)
    return np.asarray(cloud.normals)


def degrees_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.einsum("ki,ki->k", a, b), -1.0, 1.0)))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("shards", nargs="+")
    p.add_argument("--radii", type=float, nargs="+", default=[0.1, 0.2, 0.3])
    p.add_argument("--max-nn", type=int, default=128)
    p.add_argument("--point-pairs", type=int, default=4000, help="sampled per cloud pair")
    args = p.parse_args()
    urls = shard_urls(",".join(args.shards))[0]
    per_point = defaultdict(list)  # (protocol, radius) -> angles over matches
    pairwise = defaultdict(list)  # (protocol, variant) -> |delta theta| over point pairs
    count = defaultdict(int)
    rng = np.random.default_rng(0)
    for batch in reader(urls, normalize=True):
        src, tgt, pose = (batch[k][0].numpy() for k in ("src", "tgt", "pose"))
        corr = np.argwhere(batch["gt"][0, :-1, :-1].numpy() > 0.5)
        if len(corr) < 10:
            continue
        protocol = batch["meta"][0]["protocol"]
        count[protocol] += 1
        rot = pose[:3, :3]
        normals = {
            r: (estimate_normals(src, r, args.max_nn), estimate_normals(tgt, r, args.max_nn))
            for r in {*args.radii, PAPER_RADIUS}
        }
        for r in args.radii:
            ns, nt = normals[r]
            per_point[(protocol, r)].append(degrees_between(ns[corr[:, 0]] @ rot.T, nt[corr[:, 1]]))
        ns, nt = normals[PAPER_RADIUS]
        a, b = (rng.integers(0, len(corr), args.point_pairs) for _ in range(2))
        variants = {
            "eq. (1), signed": (ns, nt),
            "propagated": (propagated(src, ns), propagated(tgt, nt)),
        }
        for name, (ms, mt) in variants.items():
            ts = degrees_between(ms[corr[a, 0]], ms[corr[b, 0]])
            tt = degrees_between(mt[corr[a, 1]], mt[corr[b, 1]])
            pairwise[(protocol, name)].append(np.abs(ts - tt))
            if name.startswith("eq"):
                fold = np.abs(np.minimum(ts, 180 - ts) - np.minimum(tt, 180 - tt))
                pairwise[(protocol, "eq. (1), unsigned")].append(fold)
    print(f"Machine: {machine()}\n")
    rows = []
    for (protocol, r), arrays in sorted(per_point.items()):
        x = np.concatenate(arrays)
        rows.append(
            [protocol, f"{r:g}", count[protocol], f"{np.median(x):.1f}", f"{(x > 90).mean():.2f}"]
        )
    print_table(["protocol", "radius", "pairs", "median angle (deg)", "sign flipped"], rows)
    print()
    rows = []
    for (protocol, name), arrays in sorted(pairwise.items()):
        x = np.concatenate(arrays)
        rows.append(
            [
                protocol,
                name,
                f"{np.median(x):.1f}",
                f"{(x > 30).mean():.2f}",
                f"{(x > 90).mean():.2f}",
            ]
        )
    print_table(
        ["protocol", "angle fed (r = 0.3)", "median error (deg)", "> 30 deg", "> 90 deg"], rows
    )


if __name__ == "__main__":
    main()
