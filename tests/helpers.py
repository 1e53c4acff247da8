"""Helpers shared by the tests."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from datagen.pairs import Pair
from rocnet import ModelConfig, RoCNet
from rocnet.registration import prepare

TINY = ModelConfig(
    dim=32, heads=4, layers=2, dgcnn_channels=(32, 32), dgcnn_k=10, sinkhorn_iters=20
)


@dataclass
class Overfit:
    model: RoCNet
    pair: Pair
    losses: list[float]
    precision: float


def tensors(pair: Pair, cfg: ModelConfig = TINY) -> dict[str, torch.Tensor]:
    """The network's inputs for a pair, prepared (normalised) as ``register`` prepares them."""
    return prepare(pair.src, pair.tgt, cfg).tensors()


def gt_match(pair: Pair) -> np.ndarray:
    """(N,) the true tgt row of each src row, -1 where it has none."""
    out = np.full(len(pair.src), -1)
    out[pair.corr[:, 0]] = pair.corr[:, 1]
    return out
