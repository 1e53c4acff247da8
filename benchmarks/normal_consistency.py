"""How view-invariant are the PCA normals (eq. 1) at each radius? For each true match (i, j) of
a pair, the angle between the source normal carried by the true rotation and the target normal:
the network's attention sees angles between normals, so a normal that differs between the two
views gives the two clouds different geometric embeddings at the same surface point.

    python benchmarks/normal_consistency.py SHARDS [SHARDS ...] [--radii 0.1 0.15 0.2 0.3]

Reports, per protocol and radius, the median angle, the share of matches whose normals disagree
by more than 30 degrees, and the share whose sign flipped (angle over 90 degrees). Validation
shards only: never the Bunny.
"""

from __future__ import annotations

import argparse
import statistics
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
from common import machine, print_table  # noqa: E402

from rocnet.data import reader, shard_urls  # noqa: E402
from rocnet.normals import estimate_normals  # noqa: E402


def angles(sample: dict, radius: float, max_nn: int) -> np.ndarray:
    """Degrees between R n_src(i) and n_tgt(j) over the pair's true matches (i, j)."""
    ns = estimate_normals(sample["src"], radius, max_nn)
    nt = estimate_normals(sample["tgt"], radius, max_nn)
    i, j = sample["corr"][:, 0], sample["corr"][:, 1]
    rotated = ns[i] @ sample["pose"][:3, :3].T
    cos = np.clip(np.einsum("ki,ki->k", rotated, nt[j]), -1.0, 1.0)
    return np.degrees(np.arccos(cos))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("shards", nargs="+")
    p.add_argument("--radii", type=float, nargs="+", default=[0.1, 0.15, 0.2, 0.3])
    p.add_argument("--max-nn", type=int, default=128)
    args = p.parse_args()
    urls = shard_urls(",".join(args.shards))[0]
    per = defaultdict(list)  # (protocol, radius) -> per-pair arrays
    for batch in reader(urls, normalize=True):
        sample = {k: batch[k][0].numpy() for k in ("src", "tgt", "pose")}
        sample["corr"] = np.argwhere(batch["gt"][0, :-1, :-1].numpy() > 0.5)
        if not len(sample["corr"]):
            continue
        protocol = batch["meta"][0]["protocol"]
        for r in args.radii:
            per[(protocol, r)].append(angles(sample, r, args.max_nn))
    print(machine())
    rows = []
    for (protocol, r), arrays in sorted(per.items()):
        a = np.concatenate(arrays)
        rows.append(
            [
                protocol,
                f"{r:g}",
                len(arrays),
                f"{statistics.median(a):.1f}",
                f"{(a > 30).mean():.2f}",
                f"{(a > 90).mean():.2f}",
            ]
        )
    print_table(
        ["protocol", "radius", "pairs", "median angle (deg)", "> 30 deg", "sign flipped"], rows
    )


if __name__ == "__main__":
    main()
