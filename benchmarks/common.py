"""Shared helpers for the benchmark scripts: machine description, robust timing, and the
arguments and inputs of the scripts that score one checkpoint on named validation shards."""

from __future__ import annotations

import argparse
import itertools
import os
import platform
import statistics
import time


def machine() -> str:
    import torch

    cpu = platform.processor() or platform.machine()
    try:
        with open("/proc/cpuinfo") as f:
            cpu = next(ln.split(":", 1)[1].strip() for ln in f if ln.startswith("model name"))
    except (OSError, StopIteration):
        pass
    return (
        f"{cpu}, {os.cpu_count()} cores, torch {torch.__version__} "
        f"({torch.get_num_threads()} threads), Python {platform.python_version()}"
    )


def print_table(header: list[str], rows: list[list]) -> None:
    """A markdown table, as pasted into docs/benchmarks.md."""
    print("| " + " | ".join(header) + " |")
    print("|" + "---|" * len(header))
    for row in rows:
        print("| " + " | ".join(str(v) for v in row) + " |")


def median_time(fn, repeat: int = 5, warmup: int = 1) -> float:
    """Median wall time of ``fn()`` in seconds over ``repeat`` runs after ``warmup`` runs."""
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def named(text: str) -> tuple[str, str]:
    """An argparse type: ``NAME=VALUE`` -> (NAME, VALUE)."""
    name, sep, value = text.partition("=")
    if not sep or not name or not value:
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    return name, value


def add_checkpoint_and_val(
    p: argparse.ArgumentParser, pairs: int, model: str | None = None
) -> None:
    """``--model`` (a checkpoint; required unless ``model`` is its default), ``--val
    NAME=shards`` (repeatable) and ``--pairs`` (the first pairs of each set)."""
    kw = {"default": model} if model else {"required": True}
    p.add_argument("--model", help="a checkpoint", **kw)
    p.add_argument("--val", type=named, action="append", required=True, help="NAME=shards,...")
    p.add_argument("--pairs", type=int, default=pairs, help="the first pairs of each set")


def checkpoint(path: str):
    """The checkpoint's RoCNet in eval mode, on one torch thread (the scripts run two at once
    on two cores)."""
    import torch

    from rocnet.model import RoCNet

    torch.set_num_threads(1)
    return RoCNet.from_checkpoint(path).eval()


def val_batches(shards: str, pairs: int):
    """The first ``pairs`` pairs of ``shards``, normalised as training reads them, one a batch."""
    from rocnet.data import reader, shard_urls

    return itertools.islice(reader(shard_urls(shards)[0], batch_size=1, normalize=True), pairs)
