"""``register()`` end to end per pair, by stage, against FPFH + RANSAC on the same pairs (issue 13):
the shipped small model and the paper config (d = 96, L = 6, 100 Sinkhorn iterations), fp32 and
bf16 autocast, N = 768 / 1024 / 2048 points per cloud, on this machine's CPU threads.

The paper config's weights are untrained (timing does not depend on their values; its dustbin
score is set low so that mutual matches exist and RANSAC runs its full 500 iterations).

Then the batching question of the evaluator (issue 13, item 4): the shipped model's network on
B equal-size pairs in one batch against B calls of one pair, on one thread (an evaluator actor's
budget), in pairs per second.

    python benchmarks/inference.py [--pairs 5] [--points 768 1024 2048] [--batches 1 2 4]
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
from common import machine, median_time, print_table  # noqa: E402

from datagen.pairs import ProtocolParams, make_pair  # noqa: E402
from datagen.shapes import make_shape  # noqa: E402
from rocnet import ModelConfig, RoCNet, register  # noqa: E402
from rocnet.baselines import classical_register  # noqa: E402
from rocnet.precision import cpu_has_bf16  # noqa: E402
from rocnet.pretrained import load_pretrained  # noqa: E402
from rocnet.registration import prepare  # noqa: E402


def pairs_of(points: int, count: int) -> list:
    rng = np.random.default_rng(0)
    params = ProtocolParams(num_points=points * 4 // 3, partial_points=points)
    return [
        make_pair(
            make_shape(i % 24, seed=i, num_points=4 * points).points, "partial_noise", rng, params
        )
        for i in range(count + 1)
    ]


def stage_medians(pairs: list, models: dict, **options) -> dict[str, dict[str, float]]:
    """Each model's median ``register()`` time by stage (``RegistrationResult.timings``), in ms,
    over ``pairs`` after the first (a warm-up); the models alternate pair by pair, so a drift
    in the machine's speed reaches them alike. ``options`` go to ``register``."""
    stages: dict[str, dict[str, list[float]]] = {name: {} for name in models}
    for i, pair in enumerate(pairs):
        for name, model in models.items():
            result = register(pair.src, pair.tgt, model, **options)
            for k, v in result.timings.items():
                if i:
                    stages[name].setdefault(k, []).append(v * 1000)
    return {name: {k: statistics.median(v) for k, v in s.items()} for name, s in stages.items()}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--pairs", type=int, default=5)
    ap.add_argument("--points", type=int, nargs="+", default=[768, 1024, 2048])
    ap.add_argument("--batches", type=int, nargs="+", default=[1, 2, 4])
    args = ap.parse_args()
    torch.manual_seed(0)
    paper = RoCNet(ModelConfig()).eval()
    with torch.no_grad():
        paper.bin_score.fill_(-10.0)
    models = {"small (shipped)": load_pretrained(), "paper": paper}
    precisions = ["fp32", "bf16"] if cpu_has_bf16() else ["fp32"]
    print(f"Machine: {machine()}; native bf16: {cpu_has_bf16()}\n")
    rows = []
    for n in args.points:
        pairs = pairs_of(n, args.pairs)
        fpfh = []
        for i, pair in enumerate(pairs):
            t = time.perf_counter()
            classical_register(pair.src, pair.tgt, "fpfh_ransac")
            if i:  # the first pair warms up
                fpfh.append(time.perf_counter() - t)
        fpfh_ms = statistics.median(fpfh) * 1000
        rows.append([n, "FPFH + RANSAC", "-", "-", "-", "-", f"{fpfh_ms:.0f}", "1.00"])
        for name, model in models.items():
            for precision in precisions:
                med = stage_medians(pairs, {name: model}, precision=precision, num_points=n)[name]
                rows.append(
                    [
                        n,
                        name,
                        precision,
                        f"{med['prepare']:.0f}",
                        f"{med['network']:.0f}",
                        f"{med['pose']:.0f}",
                        f"{med['total']:.0f}",
                        f"{med['total'] / fpfh_ms:.2f}",
                    ]
                )
    print(f"Median of {args.pairs} partial + noise pairs per row (after one warm-up pair):\n")
    print_table(
        [
            "N",
            "method",
            "precision",
            "prepare (ms)",
            "network (ms)",
            "pose (ms)",
            "total (ms)",
            "total / FPFH + RANSAC",
        ],
        rows,
    )
    batching(models["small (shipped)"], pairs_of(768, max(args.batches)), args.batches)


def batching(model: RoCNet, pairs: list, batches: list[int]) -> None:
    """Network pairs per second, B pairs in one batch against B single calls, one thread."""
    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    preps = [prepare(p.src, p.tgt, model.config).tensors() for p in pairs]
    rows = []
    with torch.inference_mode():
        for b in batches:
            batch = {k: torch.cat([x[k] for x in preps[:b]]) for k in preps[0]}
            single = median_time(lambda b=b: [model(**x) for x in preps[:b]], repeat=5)
            batched = median_time(lambda batch=batch: model(**batch), repeat=5)
            rows.append([b, f"{b / single:.2f}", f"{b / batched:.2f}", f"{single / batched:.2f}"])
    torch.set_num_threads(threads)
    print("\nNetwork only, the shipped model at N = 768, 1 thread, median of 5:\n")
    print_table(
        ["pairs B", "B single calls (pairs/s)", "one batch of B (pairs/s)", "batched / single"],
        rows,
    )


if __name__ == "__main__":
    main()
