"""One way for every job to reach Ray: the cluster at ``RAY_ADDRESS`` when it is set, else a
local Ray of ``num_cpus`` CPUs without a dashboard, shut down when the job ends.
A Ray already started in this process (a test, the demo) is used as it is and left running."""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

import ray


@contextlib.contextmanager
def ray_session(num_cpus: int | None = None, log_to_driver: bool = False) -> Iterator[None]:
    if ray.is_initialized():
        yield
        return
    address = os.environ.get("RAY_ADDRESS")
    ray.init(
        address=address or None,
        num_cpus=None if address else num_cpus,
        include_dashboard=False,
        log_to_driver=log_to_driver,
    )
    try:
        yield
    finally:
        ray.shutdown()
