"""What the FPFH input (``model.local_features: fpfh``, docs/method.md "FPFH in the descriptor")
costs a pair: ``register()`` by stage with the shipped model and with the same model given the
FPFH input (its MLP started at zero, as a fine-tune from the shipped weights starts: timing does
not depend on its values), on the same partial + noise pairs in one run; then one network
forward of each, and ``point_fpfh`` on one cloud alone.

    python benchmarks/local_features.py [--pairs 9] [--points 1024]
"""

from __future__ import annotations

import argparse
import sys
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from common import machine, median_time, print_table  # noqa: E402
from inference import pairs_of, stage_medians  # noqa: E402

from pipelines.checkpoints import init_weights  # noqa: E402
from rocnet import RoCNet  # noqa: E402
from rocnet.fpfh import point_fpfh  # noqa: E402
from rocnet.pretrained import load_pretrained, pretrained_path  # noqa: E402
from rocnet.registration import prepare  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=9)
    ap.add_argument("--points", type=int, default=1024)
    args = ap.parse_args()
    shipped = load_pretrained()
    local = RoCNet(replace(shipped.config, local_features="fpfh")).eval()
    init_weights(local, str(pretrained_path()), torch.device("cpu"))
    models = {"shipped (none)": shipped, "with the FPFH input": local}
    pairs = pairs_of(args.points, args.pairs)
    print(f"Machine: {machine()}\n")

    med = stage_medians(pairs, models, num_points=args.points)  # alternating, after a warm-up
    base = med["shipped (none)"]["total"]
    rows = [
        [
            name,
            f"{m['prepare']:.0f}",
            f"{m['network']:.0f}",
            f"{m['pose']:.0f}",
            f"{m['total']:.0f}",
            f"{m['total'] / base:.2f}",
        ]
        for name, m in med.items()
    ]
    print(
        f"register(), N = {args.points}, default pose (up to 3 network passes), median of "
        f"{args.pairs} partial + noise pairs after one warm-up pair:\n"
    )
    print_table(
        ["model", "prepare (ms)", "network (ms)", "pose (ms)", "total (ms)", "total / shipped"],
        rows,
    )

    prep = prepare(pairs[1].src, pairs[1].tgt, shipped.config)  # clouds of N points already
    inputs = prep.tensors()
    with torch.inference_mode():
        forward = {
            name: median_time(lambda m=m: m(**inputs), repeat=10) for name, m in models.items()
        }
    print(
        "\nOne network forward on one pair, median of 10: "
        + ", ".join(f"{name} {t * 1000:.0f} ms" for name, t in forward.items())
    )
    pts, nrm = prep.src.astype("float64"), prep.src_normals.astype("float64")
    alone = median_time(lambda: point_fpfh(pts, nrm, local.config.fpfh_radii), repeat=20)
    print(f"point_fpfh on one cloud of {len(pts)} points, median of 20: {alone * 1000:.1f} ms")


if __name__ == "__main__":
    main()
