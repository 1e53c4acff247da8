"""RANSAC per pair: rocnet's vectorised RANSAC against Open3D's
``registration_ransac_based_on_correspondence`` with the same budget (256 matches, 50% outliers,
500 iterations, threshold 0.05), both on one thread, side by side on the same inputs. Then
rocnet's one round (the paper's 500 hypotheses) against rounds up to ``--max-iters``
(``PoseConfig.ransac_max_iters``) at 50, 80 and 90% wrong matches: the time, and the share of
pairs whose pose comes back within 1 degree.

    python benchmarks/ransac.py [--pairs 50] [--max-iters 5000]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # "on one core": set before numpy loads BLAS
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import open3d as o3d  # noqa: E402
from common import machine, print_table  # noqa: E402

from rocnet.geometry import apply_transform, random_pose, rotation_angle_deg  # noqa: E402
from rocnet.ransac import ransac_pose  # noqa: E402


def inputs(seed: int, k: int = 256, outliers: float = 0.5, noise: float = 0.01):
    rng = np.random.default_rng(seed)
    pose = random_pose(rng)
    src = rng.uniform(-1, 1, size=(k, 3))
    tgt = apply_transform(src, pose) + np.clip(rng.normal(0, noise, (k, 3)), -0.05, 0.05)
    bad = rng.permutation(k)[: int(outliers * k)]
    tgt[bad] = rng.uniform(-1, 1, size=(len(bad), 3))
    return src, tgt, pose


def open3d_ransac(src, tgt, iters, threshold, seed):
    reg = o3d.pipelines.registration
    o3d.utility.random.seed(seed)
    a = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src))
    b = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(tgt))
    corr = o3d.utility.Vector2iVector(np.stack([np.arange(len(src))] * 2, 1).astype(np.int32))
    result = reg.registration_ransac_based_on_correspondence(
        a,
        b,
        corr,
        threshold,
        reg.TransformationEstimationPointToPoint(),
        3,
        [],
        reg.RANSACConvergenceCriteria(max_iteration=iters, confidence=1.0),
    )
    return np.asarray(result.transformation)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=50)
    ap.add_argument("--iters", type=int, default=500)
    ap.add_argument("--threshold", type=float, default=0.05)
    ap.add_argument("--max-iters", type=int, default=5000)
    args = ap.parse_args()
    o3d.utility.set_verbosity_level(o3d.utility.VerbosityLevel.Error)
    times = {"rocnet": [], "open3d": []}
    errors = {"rocnet": [], "open3d": []}
    for seed in range(args.pairs):
        src, tgt, pose = inputs(seed)
        for name in times:
            fn = (lambda *a: ransac_pose(*a).transform) if name == "rocnet" else open3d_ransac
            fn(src, tgt, args.iters, args.threshold, seed)  # warm
            t = time.perf_counter()
            est = fn(src, tgt, args.iters, args.threshold, seed)
            times[name].append(time.perf_counter() - t)
            errors[name].append(float(rotation_angle_deg(pose[:3, :3].T @ est[:3, :3])))
    threads = "OMP_NUM_THREADS = OPENBLAS_NUM_THREADS = 1 (BLAS and Open3D's OpenMP)"
    print(f"Machine: {machine()}; {threads}\n")
    print_table(
        ["method", "median time per pair (ms)", "median rotation error (deg)", "max error (deg)"],
        [
            [
                n,
                f"{statistics.median(times[n]) * 1000:.2f}",
                f"{statistics.median(errors[n]):.3f}",
                f"{max(errors[n]):.3f}",
            ]
            for n in times
        ],
    )
    ratio = statistics.median(times["open3d"]) / statistics.median(times["rocnet"])
    print(
        f"\nOpen3D / rocnet median time: {ratio:.1f}x ({args.pairs} pairs, 256 matches, "
        f"50% outliers, {args.iters} iterations)"
    )
    rounds(args)


def rounds(args: argparse.Namespace) -> None:
    """One round against rounds up to --max-iters, on the same inputs, by share of outliers."""
    rows = []
    for outliers in (0.5, 0.8, 0.9):
        for budget in (None, args.max_iters):
            times, right = [], 0
            for seed in range(args.pairs):
                src, tgt, pose = inputs(seed, outliers=outliers)
                t = time.perf_counter()
                est = ransac_pose(src, tgt, args.iters, args.threshold, seed, max_iters=budget)
                times.append(time.perf_counter() - t)
                right += rotation_angle_deg(pose[:3, :3].T @ est.transform[:3, :3]) < 1.0
            rows.append(
                [
                    f"{outliers:.0%}",
                    f"one round of {args.iters}" if budget is None else f"rounds up to {budget}",
                    f"{statistics.median(times) * 1000:.2f}",
                    f"{right / args.pairs:.2f}",
                ]
            )
    print()
    print_table(
        ["wrong matches", "rocnet RANSAC", "median time per pair (ms)", "within 1 deg"], rows
    )


if __name__ == "__main__":
    main()
