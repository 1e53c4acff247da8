"""Registrations in concurrent processes: torch threads per process against processes per core.

Runs ``register()`` (the shipped model, the network's pose alone, the default 3 passes) on the
same held-back low-overlap pairs in P concurrent processes of T torch threads each, and reports
the median seconds a pair. P x T above the cores is what a test runner with one worker per core,
or an evaluator with several actors, gets when every process keeps torch's default of one
thread per core.

    python benchmarks/threads.py [--pairs 6]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
ROOT = Path(__file__).resolve().parents[1]


def worker(pairs: int) -> None:
    """One process: a warm-up pair, then the timed pairs; prints their times as JSON."""
    import time

    import numpy as np

    from datagen.pairs import make_pair
    from datagen.sources import load_generated
    from rocnet.pretrained import load_pretrained
    from rocnet.registration import register

    shapes, _ = load_generated(pairs, seed=5)
    rng = np.random.default_rng(4)
    made = [make_pair(s.points, "low_overlap_independent", rng) for s in shapes]
    model = load_pretrained()
    register(made[0].src, made[0].tgt, model, fallback="none")
    times = []
    for p in made:
        t = time.perf_counter()
        register(p.src, p.tgt, model, fallback="none")
        times.append(time.perf_counter() - t)
    print(json.dumps(times))


def run(procs: int, threads: int, pairs: int) -> float:
    """The median seconds a pair over ``procs`` concurrent processes of ``threads`` each."""
    env = {**os.environ, "OMP_NUM_THREADS": str(threads)}
    cmd = [sys.executable, __file__, "--worker", "--pairs", str(pairs)]
    jobs = [
        subprocess.Popen(cmd, env=env, cwd=ROOT, stdout=subprocess.PIPE, text=True)
        for _ in range(procs)
    ]
    times = []
    for job in jobs:
        out, _ = job.communicate()
        if job.returncode != 0:
            raise SystemExit(f"a worker failed (exit {job.returncode})")
        times += json.loads(out.strip().splitlines()[-1])
    return statistics.median(times)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--pairs", type=int, default=6)
    ap.add_argument("--worker", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker:
        return worker(args.pairs)
    from common import machine, print_table

    cores = len(os.sched_getaffinity(0))
    print(f"Machine: {machine()}; {cores} usable cores; {args.pairs} pairs per process\n")
    layouts = [(1, cores), (cores, cores), (cores, 1)]
    rows = []
    for procs, threads in layouts:
        s = run(procs, threads, args.pairs)
        rows.append([procs, threads, procs * threads, f"{s:.2f}", f"{s / procs:.2f}"])
    print_table(
        [
            "processes",
            "torch threads each",
            "threads in all",
            "median s a pair",
            "s a pair / processes",
        ],
        rows,
    )


if __name__ == "__main__":
    main()
