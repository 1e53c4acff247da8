"""Sinkhorn per call: the log-domain reference (``log_sinkhorn``, checkpointed under autograd at
large N) against the kernel form the network runs (``sinkhorn``), side by side on the same
scores, for inference and for forward + backward, at N = M = 512 / 768 / 2048.

    python benchmarks/sinkhorn.py [--iters 50]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import torch  # noqa: E402
from common import machine, median_time, print_table  # noqa: E402

from rocnet.matching import log_sinkhorn, sinkhorn  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--iters", type=int, default=50)
    args = ap.parse_args()
    torch.manual_seed(0)
    rows = []
    for n in (512, 768, 2048):
        scores = torch.randn(1, n, n) * 5
        bin_score = torch.tensor(1.0)
        times = {}
        for name, fn in (("log-domain", log_sinkhorn), ("kernels (float64)", sinkhorn)):
            with torch.inference_mode():
                times[name, "inference"] = median_time(
                    lambda f=fn, s=scores, b=bin_score: f(s, b, args.iters)
                )
            grad_scores = scores.clone().requires_grad_()

            def step(f=fn, s=grad_scores, b=bin_score):
                f(s, b, args.iters).sum().backward()

            times[name, "train"] = median_time(step, repeat=3)
        for mode in ("inference", "train"):
            ref, new = times["log-domain", mode], times["kernels (float64)", mode]
            rows.append([n, mode, f"{ref * 1000:.0f}", f"{new * 1000:.0f}", f"{ref / new:.1f}x"])
    print(f"Machine: {machine()}\n\n{args.iters} iterations, median of 5 (train: 3) calls:\n")
    print_table(["N = M", "pass", "log-domain (ms)", "kernels (ms)", "speed-up"], rows)


if __name__ == "__main__":
    main()
