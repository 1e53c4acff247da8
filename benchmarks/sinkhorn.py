"""Sinkhorn per call: the log-domain reference (``log_sinkhorn``, checkpointed under autograd at
large N) against the kernel form the network runs (``sinkhorn``), side by side on the same
scores, for inference and for forward + backward, at N = M = 512 / 768 / 2048.

Then fewer iterations at inference (issue 13): the shipped model runs 50, as it was trained.
On held-back partial + noise pairs and generated virtual scans (N = 768), the share of its K_c
matches that T iterations keep, and the time of T iterations.

    python benchmarks/sinkhorn.py [--iters 50] [--pairs 6]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import torch  # noqa: E402
from common import machine, median_time, print_table  # noqa: E402

from rocnet.matching import log_sinkhorn, sinkhorn  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--iters", type=int, default=50)
    ap.add_argument("--pairs", type=int, default=6)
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
    fewer_iterations(args.pairs)


def fewer_iterations(count: int, iters=(10, 20, 30, 50, 100), top_k: int = 256) -> None:
    """The K_c matches kept with T iterations instead of the model's own, per protocol."""
    from datagen.pairs import ProtocolParams, make_pair
    from datagen.shapes import make_shape
    from rocnet.pretrained import load_pretrained
    from rocnet.registration import prepare, select_matches

    model = load_pretrained()
    own = model.config.sinkhorn_iters
    rng = np.random.default_rng(0)
    params = ProtocolParams(num_points=1024, partial_points=768)
    shapes = [make_shape(i % 24, seed=200 + i, num_points=16384).points for i in range(count)]
    rows = []
    for protocol in ("partial_noise", "virtual_scan"):
        kept = {t: [] for t in iters}
        for points in shapes:
            pair = make_pair(points, protocol, rng, params)
            with torch.inference_mode():
                scores = model(**prepare(pair.src, pair.tgt, model.config).tensors())["scores"]
                ref = matches(sinkhorn(scores, model.bin_score, own), top_k, select_matches)
                for t in iters:
                    got = matches(sinkhorn(scores, model.bin_score, t), top_k, select_matches)
                    kept[t].append(len(ref & got) / len(ref))
        rows += [[protocol, t, f"{np.median(kept[t]):.3f}", f"{min(kept[t]):.3f}"] for t in iters]
    scores = torch.randn(1, 768, 768) * 5
    with torch.inference_mode():
        bins = model.bin_score
        ms = {t: 1000 * median_time(lambda t=t: sinkhorn(scores, bins, t)) for t in iters}
    rows = [r + [f"{ms[r[1]]:.1f}"] for r in rows]
    print(
        f"\nK_c = {top_k} matches kept against the model's own {own} iterations, N = 768, "
        f"{count} pairs per protocol:\n"
    )
    print_table(
        ["protocol", "iterations", "kept (median)", "kept (worst)", "Sinkhorn time (ms)"], rows
    )


def matches(log_assignment: torch.Tensor, top_k: int, select) -> set:
    rows, cols, _ = select(log_assignment, top_k)
    return set(zip(rows.tolist(), cols.tolist(), strict=True))


if __name__ == "__main__":
    main()
