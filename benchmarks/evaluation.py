"""Evaluator throughput: pairs per second with 1 and 2 Ray actors on the same pairs, measured
side by side (interleaved repeats on one local Ray), for a checkpoint and the given methods.

    python benchmarks/evaluation.py --model runs/demo/checkpoints/last.pt [--pairs 24] [--repeat 3]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from dataclasses import replace
from pathlib import Path

import ray

from datagen.sources import SourceConfig
from pipelines.evaluate import EvalConfig, evaluate

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import machine, print_table  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--model", required=True)
    ap.add_argument("--pairs", type=int, default=24)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--methods", nargs="+", default=["rocnet", "icp", "fpfh_ransac"])
    args = ap.parse_args()
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    base = EvalConfig(
        model=args.model,
        data="partial_noise",
        pairs=args.pairs,
        source=SourceConfig(count=24, seed=11),
        methods=tuple(args.methods),
        track=False,
        figures=0,
    )
    rates: dict[int, list[float]] = {1: [], 2: []}
    with tempfile.TemporaryDirectory() as tmp:
        evaluate(replace(base, pairs=2, workers=2, out=f"{tmp}/warm"), progress=False)
        for r in range(args.repeat):
            for workers in (1, 2) if r % 2 == 0 else (2, 1):
                t = time.perf_counter()
                evaluate(replace(base, workers=workers, out=f"{tmp}/{workers}"), progress=False)
                rates[workers].append(args.pairs / (time.perf_counter() - t))
    ray.shutdown()
    print(f"machine: {machine()}")
    print(
        f"{args.pairs} partial_noise pairs (1,024 points cropped to 768), methods "
        f"{', '.join(args.methods)}; {args.repeat} interleaved repeats, medians"
    )
    one, two = statistics.median(rates[1]), statistics.median(rates[2])
    print_table(
        ["Ray actors", "pairs / s (median)", "runs"],
        [
            [1, f"{one:.2f}", [f"{v:.2f}" for v in rates[1]]],
            [2, f"{two:.2f}", [f"{v:.2f}" for v in rates[2]]],
        ],
    )
    print(f"speed-up 2 vs 1 actors: {two / one:.2f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
