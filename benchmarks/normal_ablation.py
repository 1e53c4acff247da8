"""How much does a trained model use the normals? Training's own validation (``validate``: gap
loss, mutual-max precision, mutual max + K_c + RANSAC recall) of each checkpoint on the same
pairs, with the normals as they are, shuffled among each cloud's points, and all equal (every
angle 0: the attention's geometric term is the same for every pair of points).

    python benchmarks/normal_ablation.py SHARDS CKPT [CKPT ...] [--pairs 71]

Validation shards only: never the Bunny. Prints markdown for docs/method.md.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from common import machine, print_table  # noqa: E402

from pipelines.validation import validate  # noqa: E402
from rocnet.data import shard_urls  # noqa: E402
from rocnet.model import RoCNet  # noqa: E402


def with_normals(model: RoCNet, variant: str) -> RoCNet:
    """The model with its forward fed altered normals (the weights untouched)."""
    forward = model.forward
    gen = torch.Generator().manual_seed(0)

    def altered(src, tgt, src_normals, tgt_normals, **kw):
        if variant == "shuffled":
            src_normals = src_normals[:, torch.randperm(src_normals.shape[1], generator=gen)]
            tgt_normals = tgt_normals[:, torch.randperm(tgt_normals.shape[1], generator=gen)]
        elif variant == "all equal":
            src_normals = torch.zeros_like(src_normals) + torch.tensor([0.0, 0.0, 1.0])
            tgt_normals = torch.zeros_like(tgt_normals) + torch.tensor([0.0, 0.0, 1.0])
        return forward(src, tgt, src_normals, tgt_normals, **kw)

    model.forward = altered
    return model


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("shards")
    p.add_argument("checkpoints", nargs="+")
    p.add_argument("--pairs", type=int, default=71)
    p.add_argument("--variants", nargs="+", default=["as computed", "shuffled", "all equal"])
    args = p.parse_args()
    urls = shard_urls(args.shards)[0]
    rows = []
    for ckpt in args.checkpoints:
        for variant in args.variants:
            model = with_normals(RoCNet.from_checkpoint(ckpt), variant)
            m = validate(model, urls, args.pairs, "fp32", torch.device("cpu"))
            rows.append(
                [
                    Path(ckpt).parent.parent.name if ckpt.endswith("last.pt") else ckpt,
                    model.config.normal_angle,
                    variant,
                    f"{m['val_loss']:.3f}",
                    f"{m['val_precision']:.2f}",
                    f"{m['val_recall_5deg_0.05']:.2f}",
                ]
            )
            print(rows[-1], file=sys.stderr)
    print(f"Machine: {machine()}\n")
    print_table(
        ["model", "normal_angle", "normals", "val loss", "precision", "recall (5 deg, 0.05)"],
        rows,
    )


if __name__ == "__main__":
    main()
