"""Helpers shared by the tests."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import torch
from scipy.spatial.transform import Rotation

from datagen.pairs import Pair, visible
from datagen.shapes import make_shape
from rocnet import ModelConfig, RoCNet
from rocnet.geometry import apply_transform, random_pose
from rocnet.io import write_points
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


def write_scan_set(folder: Path, azimuths=(0, 40, 180)) -> list[np.ndarray]:
    """Range scans of one generated organic shape from cameras at these azimuths (degrees), each
    in its own frame, with a Stanford .conf of their poses (not named bun.conf). -> each scan's
    pose (scan -> common frame)."""
    folder.mkdir(parents=True, exist_ok=True)
    points = make_shape(5, 0, 16384, "organic").points.astype(np.float64)
    rng = np.random.default_rng(7)
    lines, poses = ["camera 0 0 -3 0 0 0 1"], []
    for k, deg in enumerate(azimuths):
        a = np.deg2rad(deg)
        seen = points[visible(points, 3 * np.array([np.cos(a), np.sin(a), 0.3]))]
        pose = random_pose(rng, 45.0, 0.5)  # scan -> common frame
        q = Rotation.from_matrix(pose[:3, :3].T).as_quat()  # the .conf's R, as conf_pose reads it
        write_points(folder / f"view{k}.ply", apply_transform(seen, np.linalg.inv(pose)))
        lines.append(f"bmesh view{k}.ply {' '.join(f'{v:.9g}' for v in (*pose[:3, 3], *q))}")
        poses.append(pose)
    (folder / "thing.conf").write_text("\n".join(lines) + "\n")
    return poses
