"""Datagen at full-dataset scale through the Ray path (``rocnet datagen``'s own ``run``):
peak memory of the driver and of the Ray workers, the object store, and pairs per second.

    python benchmarks/datagen_scale.py [--shapes 12000] [--pairs-per-shape 1] [--num-cpus 2]

A sampler thread reads, every half second, the driver's RSS, the unique (USS) and resident
(RSS, which counts the object-store pages a worker maps) memory of every ``ray::`` worker
process, and the object store's use (``ray memory --stats-only``). CPU time is counted per
process, so the cost of a pair is the workers' CPU-seconds over the pairs, whatever else runs on
the machine. Prints markdown for docs/benchmarks.md.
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

from pipelines.datagen import DatagenConfig, run  # noqa: E402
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
        self.worker_cpu: dict[int, float] = {}  # pid -> user + system seconds, last seen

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
                    times = p.cpu_times()
                    self.worker_cpu[p.pid] = times.user + times.system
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


def cpu_ticks() -> tuple[int, int]:
    """(all, steal) jiffies of the whole machine, from /proc/stat."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n")[0].split()[1:]]
    return sum(fields[:8]), fields[7]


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
        t, ticks = time.perf_counter(), cpu_ticks()
        driver_cpu = sum(psutil.Process().cpu_times()[:2])
        manifest = run(cfg, progress=False)
        driver_cpu = sum(psutil.Process().cpu_times()[:2]) - driver_cpu
        total = time.perf_counter() - t
        end = cpu_ticks()
        steal = (end[1] - ticks[1]) / max(1, end[0] - ticks[0])
        size = sum(p.stat().st_size for p in (Path(tmp) / "shards").glob("*.tar"))
    sampler.stop.set()
    sampler.join()
    pairs = manifest["num_samples"]
    print(
        f"Machine: {machine()}; a local Ray of {args.num_cpus} CPUs; the hypervisor took "
        f"{steal:.0%} of the machine's CPU time during the run (steal, /proc/stat)\n"
    )
    worker_cpu = sum(sampler.worker_cpu.values())
    print(
        f"{args.shapes} generated shapes ({args.points} points each), {pairs} {args.protocol} "
        f"pairs in {len(manifest['shards'])} shards of {args.shard_size}, "
        f"{size / MiB:.0f} MiB written\n"
    )
    print_table(
        ["measure", "value"],
        [
            ["wall time, whole job, Ray start included (s)", f"{total:.0f}"],
            ["pairs per second, whole job", f"{pairs / total:.1f}"],
            ["CPU-seconds of the driver (s)", f"{driver_cpu:.1f}"],
            ["CPU-seconds of the workers per pair (shapes included)", f"{worker_cpu / pairs:.3f}"],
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
