"""The training processes: which rank this is, on which device, in which process group.

torchrun-native (``env://``; gloo on CPU, NCCL on GPU). Under Ray Train the group already
exists and is used as it is.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from datetime import timedelta

import torch
import torch.distributed as dist

from rocnet.io import JobError

# Seconds that forming the process group, and then any one collective, may take before the
# rank fails (torchrun then restarts the group, or the job ends with one line). Launchers set it.
TIMEOUT_ENV = "ROCNET_DIST_TIMEOUT"
DEFAULT_TIMEOUT_S = 300.0


def dist_timeout() -> timedelta:
    raw = os.environ.get(TIMEOUT_ENV, str(DEFAULT_TIMEOUT_S))
    try:
        seconds = float(raw)
    except ValueError:
        raise ValueError(f"{TIMEOUT_ENV}={raw!r}: expected a number of seconds") from None
    if seconds <= 0:
        raise ValueError(f"{TIMEOUT_ENV}={raw!r}: must be > 0")
    return timedelta(seconds=seconds)


def join_process_group(backend: str) -> None:
    """Join the torchrun (``env://``) process group, bounded by ``ROCNET_DIST_TIMEOUT``.

    torchrun's agent shares one TCPStore with every round of workers and does not prefix its
    keys by round. A group re-formed after an elastic restart would then read the first
    round's keys (the dead workers' gloo addresses and barrier counts) and either connect to
    ports nobody listens on or wait forever. Each restart therefore gets its own key prefix
    (``TORCHELASTIC_RESTART_COUNT``), and the wait is bounded by the timeout."""
    timeout = dist_timeout()
    rank, world = int(os.environ["RANK"]), int(os.environ["WORLD_SIZE"])
    attempt = os.environ.get("TORCHELASTIC_RESTART_COUNT", "0")
    try:
        store, rank, world = next(dist.rendezvous("env://", rank, world, timeout=timeout))
        store.set_timeout(timeout)
        store = dist.PrefixStore(f"rocnet/attempt-{attempt}", store)
        dist.init_process_group(backend, store=store, rank=rank, world_size=world, timeout=timeout)
    except (RuntimeError, dist.DistError) as e:
        where = f"{os.environ.get('MASTER_ADDR')}:{os.environ.get('MASTER_PORT')}"
        raise JobError(
            f"rank {rank}: the process group of {world} ranks did not form within "
            f"{timeout.total_seconds():g} s ({TIMEOUT_ENV}) at {where} ({type(e).__name__}: "
            f"{str(e).splitlines()[0][:200]})"
        ) from e


@dataclass(frozen=True)
class Ranks:
    rank: int
    world: int
    device: torch.device
    distributed: bool
    owns_group: bool  # joined here (torchrun), so left here

    @classmethod
    def join(cls) -> Ranks:
        cuda = torch.cuda.is_available()
        owns = "RANK" in os.environ and not dist.is_initialized()
        if owns:
            join_process_group("nccl" if cuda else "gloo")
        distributed = dist.is_initialized()
        local = int(os.environ.get("LOCAL_RANK", 0))
        device = torch.device(f"cuda:{local}" if cuda else "cpu")
        if cuda:
            torch.cuda.set_device(device)
        rank = dist.get_rank() if distributed else 0
        world = dist.get_world_size() if distributed else 1
        return cls(rank, world, device, distributed, owns)

    def leave(self) -> None:
        if self.distributed:
            dist.barrier()
        if self.owns_group:
            dist.destroy_process_group()
