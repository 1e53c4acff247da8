"""Training and test pairs under the paper's protocols (following PRNet's conventions).

``make_pair(points, protocol, rng) -> Pair``: the target is R src + t with the ModelNet40 random
pose, both clouds are permuted, and the ground truth comes from provenance (which source point
each target point was made from).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rocnet.geometry import apply_transform, random_pose

PROTOCOLS = ("clean", "partial", "partial_noise")


@dataclass
class Pair:
    src: np.ndarray  # (N, 3)
    tgt: np.ndarray  # (M, 3)
    transform: np.ndarray  # (4, 4), src -> tgt
    corr: np.ndarray  # (K, 2) int32 index pairs (src row, tgt row) of true matches
    protocol: str


def farthest_subsample(points: np.ndarray, far_point: np.ndarray, keep: int) -> np.ndarray:
    """Indices of the ``keep`` points nearest to ``far_point`` (PRNet's partial crop)."""
    d = np.linalg.norm(points - far_point, axis=1)
    return np.sort(np.argpartition(d, keep - 1)[:keep])


def make_pair(
    points: np.ndarray,
    protocol: str,
    rng: np.random.Generator,
    num_points: int = 1024,
    partial_points: int = 768,
    noise_sigma: float = 0.01,
    noise_clip: float = 0.05,
) -> Pair:
    """points: (P, 3) surface samples, P >= num_points -> a Pair under ``protocol``."""
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown protocol {protocol!r}; known: {PROTOCOLS}")
    if len(points) < num_points:
        raise ValueError(f"shape has {len(points)} points, the protocol needs {num_points}")
    base = points[rng.choice(len(points), num_points, replace=False)]
    transform = random_pose(rng)
    src, tgt = base, apply_transform(base, transform)
    keep_s = keep_t = np.arange(num_points)
    if protocol != "clean":
        far = rng.random(3) + 500.0 * rng.choice([1.0, -1.0])
        keep_s = farthest_subsample(src, far, partial_points)
        keep_t = farthest_subsample(tgt, far, partial_points)
    perm_s, perm_t = rng.permutation(len(keep_s)), rng.permutation(len(keep_t))
    origin_s, origin_t = keep_s[perm_s], keep_t[perm_t]  # provenance of every row
    src, tgt = src[origin_s], tgt[origin_t]
    if protocol == "partial_noise":
        src = src + np.clip(rng.normal(0, noise_sigma, src.shape), -noise_clip, noise_clip)
        tgt = tgt + np.clip(rng.normal(0, noise_sigma, tgt.shape), -noise_clip, noise_clip)
    row_of = np.full(num_points, -1)
    row_of[origin_t] = np.arange(len(origin_t))
    tgt_rows = row_of[origin_s]
    hit = tgt_rows >= 0
    corr = np.stack([np.flatnonzero(hit), tgt_rows[hit]], axis=1).astype(np.int32)
    return Pair(src=src, tgt=tgt, transform=transform, corr=corr, protocol=protocol)
