"""Datagen at full-dataset scale through the Ray path (``rocnet datagen``'s own ``run``):
peak memory of the driver and of the Ray workers, the object store, and pairs per second.

    python benchmarks/datagen_scale.py [--shapes 12000] [--pairs-per-shape 1] [--num-cpus 2]

A sampler thread reads, every half second, the driver's RSS, the unique (USS) and resident
(RSS, which counts the object-store pages a worker maps) memory of every ``ray::`` worker
process, and the object store's use (``ray memory --stats-only``). The phases are timed apart:
making the shapes in the driver, and the shard tasks. Prints markdown for docs/benchmarks.md.
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import threading
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import psutil  # noqa: E402  (a dependency of Ray)
import ray  # noqa: E402
from common import machine, print_table  # noqa: E402

import pipelines.datagen as datagen_job  # noqa: E402
from pipelines.datagen import DatagenConfig  # noqa: E402
from rocnet.config import from_dict  # noqa: E402

MiB = 1 << 20


class Sampler(threading.Thread):
    def __init__(self, period: float = 0.5):
        super().__init__(daemon=True)
        self.period, self.stop = period, threading.Event()
        self.driver_rss = 0
        self.worker_uss = self.worker_rss = self.workers_uss_sum = 0
        self.store_bytes = 0
        self.store_objects = 0

    def workers(self):
        for p in psutil.process_iter(["cmdline"]):
            cmd = " ".join(p.info["cmdline"] or [])
            if cmd.startswith("ray::"):
                yield p

    def store(self) -> tuple[int, int]:
        if not ray.is_initialized():
            return 0, 0
        from ray._private.internal_api import memory_summary

        text = memory_summary(stats_only=True)
        m = re.search(r"Plasma memory usage (\d+) MiB, (\d+) objects", text)
        return (int(m.group(1)) * MiB, int(m.group(2))) if m else (0, 0)

    def run(self) -> None:
        me = psutil.Process()
        while not self.stop.is_set():
            self.driver_rss = max(self.driver_rss, me.memory_info().rss)
            total = 0
            for p in self.workers():
                try:
                    info = p.memory_full_info()
                except (psutil.NoSuchProcess, psutil.AccessDenied):
                    continue
                self.worker_uss = max(self.worker_uss, info.uss)
                self.worker_rss = max(self.worker_rss, info.rss)
                total += info.uss
            self.workers_uss_sum = max(self.workers_uss_sum, total)
            try:
                size, count = self.store()
            except Exception:  # the store is going away at shutdown
                size, count = 0, 0
            if size > self.store_bytes:
                self.store_bytes, self.store_objects = size, count
            self.stop.wait(self.period)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--shapes", type=int, default=12000)
    ap.add_argument("--points", type=int, default=4096, help="surface samples per shape")
    ap.add_argument("--pairs-per-shape", type=int, default=1)
    ap.add_argument("--shard-size", type=int, default=64)
    ap.add_argument("--protocol", default="partial_noise")
    ap.add_argument("--num-cpus", type=int, default=2)
    args = ap.parse_args()
    sampler = Sampler()
    sampler.start()
    phases: dict[str, float] = {}
    real_load = datagen_job.load_shapes

    def timed_load(src):
        t = time.perf_counter()
        out = real_load(src)
        phases["shapes, in the driver"] = time.perf_counter() - t
        return out

    datagen_job.load_shapes = timed_load  # time the phase inside the job's own run()
    with tempfile.TemporaryDirectory() as tmp:
        cfg = from_dict(
            DatagenConfig,
            {
                "source": {"kind": "generated", "count": args.shapes, "points": args.points},
                "protocols": {args.protocol: 1.0},
                "pairs_per_shape": args.pairs_per_shape,
                "shard_size": args.shard_size,
                "out": str(Path(tmp) / "shards"),
                "num_cpus": args.num_cpus,
            },
        )
        t = time.perf_counter()
        manifest = datagen_job.run(cfg, progress=False)
        total = time.perf_counter() - t
        size = sum(p.stat().st_size for p in (Path(tmp) / "shards").glob("*.tar"))
    sampler.stop.set()
    sampler.join()
    pairs = manifest["num_samples"]
    tasks = total - phases["shapes, in the driver"]
    print(f"Machine: {machine()}; a local Ray of {args.num_cpus} CPUs\n")
    print(
        f"{args.shapes} generated shapes ({args.points} points each), {pairs} {args.protocol} "
        f"pairs in {len(manifest['shards'])} shards of {args.shard_size}, "
        f"{size / MiB:.0f} MiB written\n"
    )
    print_table(
        ["measure", "value"],
        [
            ["wall time, whole job (s)", f"{total:.0f}"],
            ["  making the shapes in the driver (s)", f"{phases['shapes, in the driver']:.0f}"],
            ["  Ray start, shard tasks, manifest (s)", f"{tasks:.0f}"],
            ["pairs per second, whole job", f"{pairs / total:.1f}"],
            ["pairs per second, shard tasks", f"{pairs / tasks:.1f}"],
            ["CPU-seconds per pair, shard tasks", f"{args.num_cpus * tasks / pairs:.3f}"],
            ["driver peak RSS (MiB)", f"{sampler.driver_rss / MiB:.0f}"],
            ["one worker, peak USS (MiB)", f"{sampler.worker_uss / MiB:.0f}"],
            ["one worker, peak RSS incl. mapped objects (MiB)", f"{sampler.worker_rss / MiB:.0f}"],
            ["all workers, peak USS summed (MiB)", f"{sampler.workers_uss_sum / MiB:.0f}"],
            [
                "object store, peak (MiB, objects)",
                f"{sampler.store_bytes / MiB:.0f}, {sampler.store_objects}",
            ],
        ],
    )


if __name__ == "__main__":
    main()
