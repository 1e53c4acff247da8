"""Fault injection for the reliability tests (docs/reliability.md), in one place. Each hook is an
environment variable that makes a worker SIGKILL itself once, as a lost node would; a marker
file in the named folder remembers that it happened, so the retried work runs normally.

- ``ROCNET_DATAGEN_FAIL_ONCE=FOLDER``: each shard task's first attempt writes half its shard,
  then dies mid-write.
- ``ROCNET_TRAIN_KILL_AT=FOLDER:STEP:RANK``: that training rank dies on reaching STEP.
- ``ROCNET_EVAL_KILL_AT=FOLDER:N``: an evaluation actor dies at its N-th pair.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path

DATAGEN_FAIL_ONCE = "ROCNET_DATAGEN_FAIL_ONCE"
TRAIN_KILL_AT = "ROCNET_TRAIN_KILL_AT"
EVAL_KILL_AT = "ROCNET_EVAL_KILL_AT"


def die() -> None:
    os.kill(os.getpid(), signal.SIGKILL)


def first_time(folder: str | Path, name: str) -> bool:
    """True once per ``folder``/``name``: leaves the marker on the first call."""
    marker = Path(folder) / name
    if marker.exists():
        return False
    marker.touch()
    return True


def datagen_fail_dir() -> Path | None:
    """The folder of ``ROCNET_DATAGEN_FAIL_ONCE`` when it is set and exists."""
    folder = os.environ.get(DATAGEN_FAIL_ONCE)
    return Path(folder) if folder and Path(folder).is_dir() else None


def train_step(step: int, rank: int) -> None:
    spec = os.environ.get(TRAIN_KILL_AT)
    if spec:
        folder, at, who = spec.rsplit(":", 2)
        if step == int(at) and rank == int(who) and first_time(folder, "killed"):
            die()


def eval_pair(count: int) -> None:
    spec = os.environ.get(EVAL_KILL_AT)
    if spec:
        folder, _, at = spec.rpartition(":")
        if count == int(at) and first_time(folder, "killed"):
            die()


def forwarded_env() -> dict[str, str]:
    """The hooks that are set, for a Ray ``runtime_env``: they reach workers on any node."""
    names = (DATAGEN_FAIL_ONCE, TRAIN_KILL_AT, EVAL_KILL_AT)
    return {k: os.environ[k] for k in names if os.environ.get(k)}
