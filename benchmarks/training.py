"""Training throughput per process on these CPUs: the paper config and the small one, N-point
partial + noise pairs, batch 1, fp32 and bf16 autocast (where the CPU has native bf16), and the
small one with fewer Sinkhorn iterations; against the reader's throughput on the same shards:
the loader must never be the bottleneck.

    python benchmarks/training.py [--steps 6] [--points 384 768]
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from common import machine, print_table  # noqa: E402

from datagen.pairs import ProtocolParams  # noqa: E402
from datagen.shards import plan, shard_samples, write_shard  # noqa: E402
from datagen.sources import load_generated  # noqa: E402
from rocnet.config import ModelConfig  # noqa: E402
from rocnet.data import reader, take  # noqa: E402
from rocnet.matching import gap_loss  # noqa: E402
from rocnet.model import RoCNet  # noqa: E402
from rocnet.precision import autocast, cpu_has_bf16  # noqa: E402

SMALL = ModelConfig(dim=64, layers=3, dgcnn_channels=(64, 64, 128), sinkhorn_iters=50)
CONFIGS = {
    "paper (d=96, L=6)": ModelConfig(),
    "small (d=64, L=3)": SMALL,
    "small, 20 Sinkhorn iterations": dataclasses.replace(SMALL, sinkhorn_iters=20),
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--points", type=int, nargs="+", default=[384, 768])
    args = ap.parse_args()
    precisions = ["fp32", "bf16"] if cpu_has_bf16() else ["fp32"]
    shapes, _ = load_generated(16)
    rows, read_rates = [], []
    for points in args.points:
        params = ProtocolParams(num_points=points * 4 // 3, partial_points=points)
        with tempfile.TemporaryDirectory() as tmp:
            for i, items in enumerate(plan(16, 2, {"partial_noise": 1.0}, 8, 0)):
                samples, _ = shard_samples(shapes, items, i, 0, params, ModelConfig())
                write_shard(tmp, f"shard-{i:06d}.tar", samples)
            urls = sorted(str(p) for p in Path(tmp).glob("shard-*.tar"))
            t = time.perf_counter()
            stream = reader(urls, resampled=True, normalize=True, shuffle=16)
            read_rate = sum(1 for _ in take(stream, 200)) / (time.perf_counter() - t)
            read_rates.append(f"{read_rate:.0f} at N = {points}")
            for name, cfg in CONFIGS.items():
                for precision in precisions if "Sinkhorn" not in name else ["fp32"]:
                    rate = steps_per_second(cfg, urls, precision, args.steps)
                    rows.append(
                        [points, name, precision, f"{rate:.2f}", f"{read_rate / rate:.0f}x"]
                    )
    print(f"Machine: {machine()}; native bf16: {cpu_has_bf16()}\n")
    print_table(
        ["N", "config", "precision", "training samples per second (1 process)", "reader headroom"],
        rows,
    )
    print(
        f"\nReader (resampled, normalised, shuffle 16, batch 1), samples per second: "
        f"{', '.join(read_rates)}"
    )


def steps_per_second(cfg: ModelConfig, urls: list[str], precision: str, steps: int) -> float:
    """Forward + gap loss + backward + Adam at batch 1, median over ``steps`` after one."""
    torch.manual_seed(0)
    model = RoCNet(cfg).train()
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    times = []
    for batch in take(reader(urls, resampled=True, normalize=True), steps + 1):
        t = time.perf_counter()
        x = {k: batch[k] for k in ("src", "tgt", "src_normals", "tgt_normals")}
        with autocast(precision, torch.device("cpu")):
            out = model(**x)
        loss = gap_loss(out["log_assignment"], batch["gt"])
        opt.zero_grad()
        loss.backward()
        opt.step()
        times.append(time.perf_counter() - t)
    return 1 / statistics.median(times[1:])


if __name__ == "__main__":
    main()
