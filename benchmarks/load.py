"""Load: the evaluator over 2,000 pairs and datagen over 100 shards, watching memory and file
descriptors (issue 7). A small random-weights model is enough: the point is the pipeline.

    python benchmarks/load.py [--pairs 2000] [--shards 100]

Evaluator: resident memory of the driver plus every Ray worker process, sampled when the driver
hands out pair 200 and pair N. Datagen: the driver's open file descriptors and resident memory
after 10 shards and after ``--shards`` shards, in one Ray session.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np
import psutil
import ray

from datagen.pairs import ProtocolParams, make_pair
from datagen.shapes import make_shape
from pipelines.actor_pool import run_pairs
from pipelines.evaluate import EvalConfig
from rocnet.config import ModelConfig
from rocnet.evaluation import EvalPair
from rocnet.model import RoCNet, save_checkpoint

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import machine, print_table  # noqa: E402

SMALL = ModelConfig(dim=32, layers=2, dgcnn_channels=(32, 32), dgcnn_k=10, sinkhorn_iters=20)


def ray_rss_mb() -> float:
    """Resident memory of this process and of every Ray worker process, in MiB."""
    total = psutil.Process().memory_info().rss
    for p in psutil.process_iter(["cmdline"]):
        try:
            if any("default_worker.py" in c for c in p.info["cmdline"] or []):
                total += p.memory_info().rss
        except (psutil.NoSuchProcess, psutil.AccessDenied):
            continue
    return total / 2**20


def evaluator_load(n: int, tmp: str) -> dict:
    ckpt = Path(tmp) / "small.pt"
    save_checkpoint(ckpt, RoCNet(SMALL))
    params = ProtocolParams(num_points=256, partial_points=192)
    samples: dict[int, float] = {}

    def pairs():
        for i in range(n):
            if i + 1 in (200, n):
                samples[i + 1] = ray_rss_mb()
            rng = np.random.default_rng(i)
            p = make_pair(make_shape(i % 24, i).points, "partial_noise", rng, params)
            yield EvalPair(f"p{i}", "partial_noise", p.src, p.tgt, p.transform, p.corr)

    cfg = EvalConfig(model=str(ckpt), methods=("rocnet",), workers=2, figures=0)
    rows, _ = run_pairs(pairs(), {"rocnet": {"uri": str(ckpt)}}, cfg, None, progress=True, total=n)
    assert len({r["pair"] for r in rows}) == n
    return samples


def datagen_load(shards: int, tmp: str) -> dict:
    from datagen.sources import load_generated
    from pipelines.shard_tasks import generate

    shapes, _ = load_generated(8, seed=3)
    params = ProtocolParams(num_points=128, partial_points=96)
    out = {}
    for count in (10, shards):
        many = (shapes * (count // len(shapes) + 1))[:count]  # one pair per shard
        generate(
            [ray.put(many)],
            len(many),
            f"{tmp}/shards-{count}",
            {"partial_noise": 1.0},
            1,
            1,
            0,
            params,
            ModelConfig(),
            {"config_hash": ""},
            progress=False,
        )
        written = len(list(Path(f"{tmp}/shards-{count}").glob("shard-*.tar")))
        out[count] = (written, len(os.listdir("/proc/self/fd")), ray_rss_mb())
    return out


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=2000)
    ap.add_argument("--shards", type=int, default=100)
    args = ap.parse_args()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    with tempfile.TemporaryDirectory() as tmp:
        ev = evaluator_load(args.pairs, tmp)
        dg = datagen_load(args.shards, tmp)
    ray.shutdown()
    print(f"machine: {machine()}")
    first, last = ev[200], ev[args.pairs]
    print_table(
        ["evaluator, pairs handed out", "RSS of driver + Ray workers (MiB)"],
        [[200, f"{first:.0f}"], [args.pairs, f"{last:.0f}"]],
    )
    growth = 100 * (last / first - 1)
    print(f"growth from pair 200 to {args.pairs}: {growth:+.1f}% (goal: within 10%)")
    print_table(
        ["datagen run", "shards written", "driver open fds", "RSS (MiB)"],
        [[f"{k} shards", *v[:2], f"{v[2]:.0f}"] for k, v in dg.items()],
    )
    return 0


if __name__ == "__main__":
    sys.exit(main())
