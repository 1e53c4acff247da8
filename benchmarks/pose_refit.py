"""Pose estimation variants on one model's assignments: the network runs once per validation
pair, then each variant (PoseConfig overrides) estimates the pose from the same assignment
(``rocnet.registration.pose_from_assignment``, as ``register`` does). Recall, rotation error and
the median time of the pose stage per pair, one Markdown table, a row per set and variant.

    python benchmarks/pose_refit.py --model rocnet/weights/rocnet-small.pt \\
        --val scans=runs/scans/shards/val-large-scans --pairs 256 \\
        --variant paper=candidate_iters=0 --variant refit=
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
from common import (  # noqa: E402
    add_checkpoint_and_val,
    checkpoint,
    machine,
    print_table,
    val_batches,
)

from pipelines.validation import inputs  # noqa: E402
from rocnet.config import PoseConfig, load_config  # noqa: E402
from rocnet.metrics import registration_metrics  # noqa: E402
from rocnet.registration import pose_from_assignment  # noqa: E402


def variant(text: str) -> tuple[str, PoseConfig]:
    """NAME=key=value,key=value (empty: the defaults) -> (NAME, PoseConfig)."""
    name, sep, value = text.partition("=")
    if not sep or not name:
        raise argparse.ArgumentTypeError(f"expected NAME=key=value,..., got {text!r}")
    items = [kv for kv in value.split(",") if kv.strip()]
    try:
        return name, load_config(PoseConfig, None, items)
    except ValueError as e:
        raise argparse.ArgumentTypeError(f"--variant {text!r}: {e}") from None


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_checkpoint_and_val(p, 256)
    p.add_argument("--variant", type=variant, action="append", required=True, help="NAME=k=v,...")
    args = p.parse_args()
    model = checkpoint(args.model)
    rows = []
    for set_name, shards in args.val:
        estimates = {name: [] for name, _ in args.variant}
        times = {name: [] for name, _ in args.variant}
        truths = []
        for batch in val_batches(shards, args.pairs):
            with torch.inference_mode():
                log_assignment = model(**inputs(batch, torch.device("cpu")))["log_assignment"]
            src, tgt = batch["src"][0].numpy(), batch["tgt"][0].numpy()
            truths.append(batch["pose"][0].numpy())
            for name, pose in args.variant:
                t = time.perf_counter()
                est = pose_from_assignment(log_assignment, src, tgt, pose)[3]
                times[name].append(time.perf_counter() - t)
                estimates[name].append(est.transform)
        for name, _ in args.variant:
            m = registration_metrics(np.stack(estimates[name]), np.stack(truths))
            rows.append(
                [
                    set_name,
                    name,
                    f"{m['recall_5deg_0.05']:.3f}",
                    f"{m['recall_1deg_0.01']:.3f}",
                    f"{m['rot_err_median']:.2f}",
                    f"{statistics.median(times[name]) * 1000:.1f}",
                    len(truths),
                ]
            )
            print(" ".join(map(str, rows[-1])), flush=True)
    print(f"\nMachine: {machine()}; model {args.model}\n")
    header = ["set", "variant", "recall (5deg, 0.05r)", "recall (1deg, 0.01r)"]
    header += ["median R (deg)", "pose (ms, median)", "pairs"]
    print_table(header, rows)


if __name__ == "__main__":
    main()
