"""Candidate checkpoints side by side on the same validation shards, with the trainer's own
validation (``pipelines.validation.validate``: the gap loss, the matching metrics, and mutual
max + top K_c + RANSAC as ``register()`` does it). One Markdown table, a row per set and model.

    python benchmarks/validate_candidates.py --model v8=rocnet/weights/rocnet-small.pt \\
        --model v9=runs/scans/train-v9-turn90-longer/checkpoints/last.pt \\
        --val turned=runs/scans/shards/val-generated-turn90,runs/scans/shards/val-modelnet-turn90 \\
        --val plain=runs/scans/shards/val-generated,runs/scans/shards/val-modelnet --pairs 77
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from common import named  # noqa: E402

from pipelines.validation import validate  # noqa: E402
from rocnet.data import shard_urls  # noqa: E402
from rocnet.model import RoCNet  # noqa: E402

COLUMNS = (
    ("val_recall_5deg_0.05", "recall (5 deg, 0.05r)"),
    ("val_kc_inlier_ratio", "K_c inliers"),
    ("val_rot_err_median", "median R error (deg)"),
    ("val_loss", "gap loss"),
)


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--model", type=named, action="append", required=True, help="NAME=ckpt.pt")
    p.add_argument("--val", type=named, action="append", required=True, help="NAME=shards,...")
    p.add_argument("--pairs", type=int, default=77)
    args = p.parse_args()
    models = {name: RoCNet.from_checkpoint(path) for name, path in args.model}
    rows = []
    for set_name, shards in args.val:
        urls = shard_urls(shards)[0]
        for name, model in models.items():
            m = validate(model, urls, args.pairs, "fp32", torch.device("cpu"))
            rows.append((set_name, name, m))
            line = ", ".join(f"{k}={m.get(k, float('nan')):.4g}" for k, _ in COLUMNS)
            print(f"{set_name} {name}: {line}", flush=True)
    print()
    print("| validation pairs | model | " + " | ".join(h for _, h in COLUMNS) + " |")
    print("|---|---|" + "---:|" * len(COLUMNS))
    for set_name, name, m in rows:
        cells = " | ".join(f"{m.get(k, float('nan')):.3g}" for k, _ in COLUMNS)
        print(f"| {set_name} | {name} | {cells} |")


if __name__ == "__main__":
    main()
