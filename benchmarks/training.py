"""Training throughput per process on these CPUs (the paper config and a small one, 768-point
partial + noise pairs, batch 1), against the reader's throughput on the same shards: the loader
must never be the bottleneck.

    python benchmarks/training.py [--steps 6]
"""

from __future__ import annotations

import argparse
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

CONFIGS = {
    "paper (d=96, L=6)": ModelConfig(),
    "small (d=64, L=3)": ModelConfig(
        dim=64, layers=3, dgcnn_channels=(64, 64, 128), sinkhorn_iters=50
    ),
}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--steps", type=int, default=6)
    args = ap.parse_args()
    shapes, _ = load_generated(16)
    with tempfile.TemporaryDirectory() as tmp:
        for i, items in enumerate(plan(16, 2, {"partial_noise": 1.0}, 8, 0)):
            samples, _ = shard_samples(shapes, items, i, 0, ProtocolParams(), ModelConfig())
            write_shard(tmp, f"shard-{i:06d}.tar", samples)
        urls = sorted(str(p) for p in Path(tmp).glob("shard-*.tar"))
        t = time.perf_counter()
        n = sum(1 for _ in take(reader(urls, resampled=True, normalize=True, shuffle=16), 200))
        read_rate = n / (time.perf_counter() - t)
        rows = []
        for name, cfg in CONFIGS.items():
            torch.manual_seed(0)
            model = RoCNet(cfg).train()
            opt = torch.optim.Adam(model.parameters(), lr=1e-4)
            times = []
            for batch in take(reader(urls, resampled=True, normalize=True), args.steps + 1):
                t = time.perf_counter()
                x = {k: batch[k] for k in ("src", "tgt", "src_normals", "tgt_normals")}
                loss = gap_loss(model(**x)["log_assignment"], batch["gt"])
                opt.zero_grad()
                loss.backward()
                opt.step()
                times.append(time.perf_counter() - t)
            rate = 1 / statistics.median(times[1:])
            rows.append([name, f"{rate:.2f}", f"{read_rate / rate:.0f}x"])
    print(f"Machine: {machine()}\n")
    print_table(["config", "training samples per second (1 process)", "reader headroom"], rows)
    print(
        f"\nReader (resampled, normalised, shuffle 16, batch 1): {read_rate:.0f} samples per second"
    )


if __name__ == "__main__":
    main()
