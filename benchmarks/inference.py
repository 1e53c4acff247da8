"""Full-model inference per pair at N = 768 with the paper config (d = 96, L = 6, binned
attention, 100 Sinkhorn iterations), on this machine's CPU cores: ``register()`` end to end and
its stages (subsample + normalise + PCA normals, network, RANSAC).

The weights are untrained: timing does not depend on their values. The dustbin score is set low
so that mutual matches exist and RANSAC runs its full 500 iterations on K_c = 256 matches.

    python benchmarks/inference.py [--points 768] [--pairs 10]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from common import machine, print_table  # noqa: E402

from datagen.pairs import ProtocolParams, make_pair  # noqa: E402
from datagen.shapes import make_shape  # noqa: E402
from rocnet import ModelConfig, RoCNet, register  # noqa: E402
from rocnet.normals import estimate_normals  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=768)
    ap.add_argument("--pairs", type=int, default=10)
    args = ap.parse_args()
    torch.manual_seed(0)
    model = RoCNet(ModelConfig()).eval()
    with torch.no_grad():
        model.bin_score.fill_(-10.0)
    rng = np.random.default_rng(0)
    stages: dict[str, list[float]] = {}
    normals_1024 = []
    full = args.points * 4 // 3
    for i in range(args.pairs + 1):
        shape = make_shape(i % 24, seed=i)
        params = ProtocolParams(num_points=full, partial_points=args.points)
        pair = make_pair(shape.points, "partial_noise", rng, params)
        result = register(pair.src, pair.tgt, model)
        pts = shape.points[:1024]
        t = time.perf_counter()
        estimate_normals(pts)
        normals_1024.append(time.perf_counter() - t)
        if i == 0:
            continue  # warm-up
        for k, v in result.timings.items():
            stages.setdefault(k, []).append(v)
    print(f"Machine: {machine()}\n")
    print(
        f"register() on partial + noise pairs of {args.points} points, paper config, "
        f"median of {args.pairs} pairs:\n"
    )
    print_table(
        ["stage", "median (ms)"],
        [[k, f"{statistics.median(v) * 1000:.0f}"] for k, v in stages.items()],
    )
    print(
        f"\nPCA normals of 1,024 points (r = 0.3, K_nn = 128): "
        f"{statistics.median(normals_1024[1:]) * 1000:.1f} ms median"
    )


if __name__ == "__main__":
    main()
