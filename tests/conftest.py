"""Shared fixtures: a tiny RoCNet overfitted on one generated pair (trained once per session)."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch

from datagen.pairs import ProtocolParams, make_pair
from datagen.shapes import make_shape
from rocnet import RoCNet
from rocnet.matching import dense_assignment, gap_loss, mutual_max
from tests.helpers import TINY, Overfit, gt_match, tensors

os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")

# `make test` runs one pytest-xdist worker per core. Each worker, and each process it starts
# (CLI runs, torchrun ranks, Ray workers), gets its share of the cores: torch's default of one
# thread per core in every worker oversubscribes them, and its threads then wait on each other
# (on 2 cores, two concurrent 2-thread registrations took 2.4 times as long a pair as two
# 1-thread ones: benchmarks/threads.py, docs/benchmarks.md).
_workers = int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "1"))
if _workers > 1:
    os.environ.setdefault("OMP_NUM_THREADS", str(max(1, len(os.sched_getaffinity(0)) // _workers)))
    torch.set_num_threads(int(os.environ["OMP_NUM_THREADS"]))


@pytest.fixture(scope="session")
def overfit() -> Overfit:
    """Train TINY on a single partial pair (256 -> 192 points) for 80 Adam steps."""
    torch.manual_seed(0)
    rng = np.random.default_rng(0)
    params = ProtocolParams(num_points=256, partial_points=192)
    pair = make_pair(make_shape(3, 0).points, "partial", rng, params)
    model = RoCNet(TINY)
    x = tensors(pair)
    gt = dense_assignment(torch.as_tensor(pair.corr), len(pair.src), len(pair.tgt))[None]
    opt = torch.optim.Adam(model.parameters(), lr=3e-3)
    losses = []
    for _ in range(80):
        loss = gap_loss(model(**x)["log_assignment"], gt, TINY.gap_alpha)
        opt.zero_grad()
        loss.backward()
        opt.step()
        losses.append(loss.item())
    model.eval()
    with torch.no_grad():
        match, _ = mutual_max(model(**x)["log_assignment"])
    match = match[0].numpy()
    truth = gt_match(pair)
    precision = float(((match == truth) & (match >= 0)).sum() / max((match >= 0).sum(), 1))
    return Overfit(model=model, pair=pair, losses=losses, precision=precision)
