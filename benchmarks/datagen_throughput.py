"""Datagen throughput with 1 and 2 Ray workers, the cost of one pair by stage, and the reader's
throughput, on generated shapes under partial + noise (768-point pairs).

    python benchmarks/datagen_throughput.py [--shapes 96] [--pairs-per-shape 4] [--shard-size 8]
"""

from __future__ import annotations

import argparse
import io
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402
import ray  # noqa: E402
from common import machine, print_table  # noqa: E402

from datagen.pairs import ProtocolParams, make_pair  # noqa: E402
from datagen.shards import pair_sample, write_tar  # noqa: E402
from datagen.sources import load_generated, load_modelnet_h5  # noqa: E402
from pipelines.shard_tasks import generate  # noqa: E402
from rocnet.config import ModelConfig  # noqa: E402
from rocnet.data import reader  # noqa: E402
from rocnet.registration import prepare  # noqa: E402

SHARED = Path(__file__).resolve().parents[2] / "shared" / "data"


def stage_costs(shapes, n: int = 40) -> dict[str, float]:
    cfg, params = ModelConfig(), ProtocolParams()
    out = {"crop + pose + noise": [], "normals": [], "encode + write": []}
    rng = np.random.default_rng(0)
    for i in range(n):
        shape = shapes[i % len(shapes)]
        t = time.perf_counter()
        pair = make_pair(shape.points, "partial_noise", rng, params)
        out["crop + pose + noise"].append(time.perf_counter() - t)
        t = time.perf_counter()
        prepare(pair.src, pair.tgt, cfg)
        out["normals"].append(time.perf_counter() - t)
        t = time.perf_counter()
        sample = pair_sample(pair, shape, cfg, f"{i:05d}", 0)  # includes normals again
        write_tar(io.BytesIO(), [sample])
        out["encode + write"].append(time.perf_counter() - t - out["normals"][-1])
    return {k: statistics.median(v) for k, v in out.items()}


def loading_cost() -> dict[str, float]:
    t = time.perf_counter()
    load_generated(24)
    costs = {"load: generated shape": (time.perf_counter() - t) / 24}
    h5 = SHARED / "modelnet40_ply_hdf5_2048_subset"
    if h5.is_dir():
        t = time.perf_counter()
        shapes, _ = load_modelnet_h5(h5, "train")
        costs["load: ModelNet40 h5 shape"] = (time.perf_counter() - t) / len(shapes)
    return costs


def throughput(shapes, workers: int, args, out: Path) -> float:
    ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False)
    try:
        # Warm-up: start the workers and import torch / Open3D in them before timing.
        generate(
            [ray.put(shapes[: 2 * workers])],
            2 * workers,
            str(out / "warmup"),
            {"partial_noise": 1.0},
            1,
            1,
            0,
            ProtocolParams(),
            ModelConfig(),
            {},
            progress=False,
        )
        t = time.perf_counter()
        m = generate(
            [ray.put(shapes)],
            len(shapes),
            str(out / "run"),
            {"partial_noise": 1.0},
            args.pairs_per_shape,
            args.shard_size,
            0,
            ProtocolParams(),
            ModelConfig(),
            {},
            progress=False,
        )
        return m["num_samples"] / (time.perf_counter() - t)
    finally:
        ray.shutdown()


def _plain_worker(args: tuple[int, int, int]) -> tuple[int, float]:
    """One process generating shards without Ray or writing: the compute-only rate."""
    from threadpoolctl import threadpool_limits

    from datagen.shards import plan, shard_samples

    worker, workers, num_shapes = args
    shapes, _ = load_generated(num_shapes)
    shards = plan(num_shapes, 4, {"partial_noise": 1.0}, 8, 0)[worker::workers]
    with threadpool_limits(1):
        shard_samples(shapes, shards[0], 0, 0, ProtocolParams(), ModelConfig())  # warm-up
        t, n = time.perf_counter(), 0
        for i, items in enumerate(shards[1:]):
            n += len(shard_samples(shapes, items, i, 0, ProtocolParams(), ModelConfig())[0])
        return n, time.perf_counter() - t


def plain_processes(workers: int, num_shapes: int) -> float:
    import multiprocessing as mp

    with mp.get_context("spawn").Pool(workers) as pool:
        results = pool.map(_plain_worker, [(w, workers, num_shapes) for w in range(workers)])
    return sum(n for n, _ in results) / max(t for _, t in results)


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--shapes", type=int, default=96)
    ap.add_argument("--pairs-per-shape", type=int, default=4)
    ap.add_argument("--shard-size", type=int, default=8)
    ap.add_argument("--repeat", type=int, default=3)
    args = ap.parse_args()
    shapes, _ = load_generated(args.shapes)
    with tempfile.TemporaryDirectory() as tmp:
        # Interleaved repeats (1, 2, 1, 2, ...): this machine's speed drifts between runs.
        runs: dict[int, list[float]] = {1: [], 2: []}
        for r in range(args.repeat):
            for w in (1, 2):
                runs[w].append(throughput(shapes, w, args, Path(tmp) / f"w{w}-{r}"))
        rates = {w: statistics.median(v) for w, v in runs.items()}
        plain = {w: plain_processes(w, args.shapes) for w in (1, 2)}
        urls = sorted(str(p) for p in (Path(tmp) / "w2-0" / "run").glob("shard-*.tar"))
        for _ in reader(urls):  # warm the page cache
            pass
        t = time.perf_counter()
        count = sum(len(b["meta"]) for b in reader(urls, batch_size=1))
        read_rate = count / (time.perf_counter() - t)
    costs = {**loading_cost(), **stage_costs(shapes)}
    print(f"Machine: {machine()}\n")
    n = args.shapes * args.pairs_per_shape
    print(
        f"Ray datagen, {n} partial + noise pairs in shards of {args.shard_size}, median of "
        f"{args.repeat} interleaved runs (each: {[round(x, 1) for x in runs[1]]} and "
        f"{[round(x, 1) for x in runs[2]]}):\n"
    )
    print_table(
        ["workers", "Ray datagen, pairs per second", "plain processes, no Ray, no writes"],
        [[w, f"{r:.1f}", f"{plain[w]:.1f}"] for w, r in rates.items()],
    )
    print(
        f"\nSecond worker: {rates[2] / rates[1]:.2f}x with Ray, "
        f"{plain[2] / plain[1]:.2f}x for plain processes\n"
    )
    print_table(
        ["stage of one pair", "median (ms)"], [[k, f"{v * 1000:.1f}"] for k, v in costs.items()]
    )
    print(
        f"\nReader (decode without pickle + dense ground truth + collate, batch 1): "
        f"{read_rate:.0f} samples per second, one process"
    )


if __name__ == "__main__":
    main()
