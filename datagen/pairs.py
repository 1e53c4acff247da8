"""Training and test pairs under the paper's protocols (following PRNet's conventions) and the
harder ones users meet.

``make_pair(points, protocol, rng) -> Pair``: the target is R src + t with the ModelNet40 random
pose, both clouds are permuted, and the ground truth comes from provenance (which source point
each target point was made from) or, where no point is shared, from mutual nearest neighbours
under a radius.

- ``clean``: ``num_points`` points, tgt = R src + t.
- ``partial``: then the ``partial_points`` nearest neighbours of one random far point are kept in
  each cloud (PRNet's ``farthest_subsample_points``, the same point for both).
- ``partial_noise``: as partial, plus Gaussian noise (sigma 0.01) clipped to [-0.05, 0.05],
  independently per cloud.
- ``independent``: src and tgt are disjoint samples of the same surface (no point coincides),
  with noise, cropped as ``partial``.
- ``low_overlap``: RPMNet's protocol: each cloud is cropped independently by a random plane
  through its centroid, keeping 70% of its points; with noise. Combine with independent sampling
  through ``low_overlap_independent``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from rocnet.geometry import apply_transform, random_pose

PROTOCOLS = (
    "clean", "partial", "partial_noise", "independent", "low_overlap", "low_overlap_independent",
)  # fmt: skip


# "real": a pair of real scans of one object with their true poses (``make_real_pair``).
ALL_PROTOCOLS = (*PROTOCOLS, "real")


@dataclass(frozen=True)
class ProtocolParams:
    num_points: int = 1024  # paper: 1,024 points per cloud
    partial_points: int = 768  # paper: the 768 nearest neighbours of a far point
    noise_sigma: float = 0.01  # paper: sigma 0.01 ...
    noise_clip: float = 0.05  # ... clipped to [-0.05, 0.05]
    keep_ratio: float = 0.7  # RPMNet: a random plane keeps 70% of each cloud
    match_radius: float = 0.05  # ground truth by mutual nearest neighbour where nothing is shared
    max_angle_deg: float = 45.0  # ModelNet40 protocol
    max_translation: float = 0.5


@dataclass
class Pair:
    src: np.ndarray  # (N, 3)
    tgt: np.ndarray  # (M, 3)
    transform: np.ndarray  # (4, 4), src -> tgt
    corr: np.ndarray  # (K, 2) int32 index pairs (src row, tgt row) of true matches
    protocol: str
    meta: dict = field(default_factory=dict)


def farthest_subsample(points: np.ndarray, far_point: np.ndarray, keep: int) -> np.ndarray:
    """Indices of the ``keep`` points nearest to ``far_point`` (PRNet's partial crop), sorted."""
    d = np.linalg.norm(points - far_point, axis=1)
    return np.sort(np.argpartition(d, keep - 1)[:keep])


def plane_crop(points: np.ndarray, normal: np.ndarray, keep: int) -> np.ndarray:
    """Indices of the ``keep`` points furthest along ``normal`` (a plane through the centroid,
    moved so that it keeps exactly ``keep`` points), sorted."""
    side = (points - points.mean(0)) @ normal
    return np.sort(np.argpartition(-side, keep - 1)[:keep])


def mutual_nearest(src: np.ndarray, tgt: np.ndarray, transform: np.ndarray, radius: float):
    """(K, 2) mutual nearest neighbours of R src + t and tgt closer than ``radius``."""
    moved = apply_transform(src, transform)
    d_st, j = cKDTree(tgt).query(moved)
    _, i_back = cKDTree(moved).query(tgt)
    i = np.arange(len(src))
    ok = (i_back[j] == i) & (d_st < radius)
    return np.stack([i[ok], j[ok]], axis=1).astype(np.int32)


def _noise(shape, rng, p: ProtocolParams) -> np.ndarray:
    return np.clip(rng.normal(0.0, p.noise_sigma, shape), -p.noise_clip, p.noise_clip)


def _random_direction(rng: np.random.Generator) -> np.ndarray:
    v = rng.normal(size=3)
    return v / np.linalg.norm(v)


def make_pair(
    points: np.ndarray,
    protocol: str,
    rng: np.random.Generator,
    params: ProtocolParams | None = None,
) -> Pair:
    """points: (P, 3) surface samples of one shape -> a Pair under ``protocol``."""
    p = params or ProtocolParams()
    if protocol not in PROTOCOLS:
        raise ValueError(f"unknown protocol {protocol!r}; known: {', '.join(PROTOCOLS)}")
    independent = protocol in ("independent", "low_overlap_independent")
    need = 2 * p.num_points if independent else p.num_points
    if len(points) < need:
        raise ValueError(f"shape has {len(points)} points, protocol {protocol} needs {need}")
    transform = random_pose(rng, p.max_angle_deg, p.max_translation)
    order = rng.permutation(len(points))
    base_s = order[: p.num_points]
    base_t = order[p.num_points : 2 * p.num_points] if independent else base_s
    src, tgt = points[base_s], apply_transform(points[base_t], transform)
    meta: dict = {"protocol": protocol}

    if protocol in ("partial", "partial_noise", "independent"):
        far = rng.random(3) + 500.0 * rng.choice([1.0, -1.0])
        keep_s = farthest_subsample(src, far, p.partial_points)
        keep_t = farthest_subsample(tgt, far, p.partial_points)
        meta["far_point"] = far.round(6).tolist()
    elif protocol.startswith("low_overlap"):
        keep = int(round(p.keep_ratio * p.num_points))
        n_s, n_t = _random_direction(rng), _random_direction(rng)
        keep_s, keep_t = plane_crop(src, n_s, keep), plane_crop(tgt, n_t, keep)
        meta["crop_normals"] = [n_s.round(6).tolist(), n_t.round(6).tolist()]
    else:
        keep_s = keep_t = np.arange(p.num_points)

    perm_s, perm_t = rng.permutation(len(keep_s)), rng.permutation(len(keep_t))
    rows_s, rows_t = keep_s[perm_s], keep_t[perm_t]  # each row's index in the base samples
    src, tgt = src[rows_s], tgt[rows_t]
    if protocol not in ("clean", "partial"):
        src = src + _noise(src.shape, rng, p)
        tgt = tgt + _noise(tgt.shape, rng, p)
        meta.update(noise_sigma=p.noise_sigma, noise_clip=p.noise_clip)

    if independent:
        corr = mutual_nearest(src, tgt, transform, p.match_radius)
        meta["match_radius"] = p.match_radius
    else:  # provenance: tgt row j was made from base point rows_t[j]
        row_of = np.full(p.num_points, -1)
        row_of[rows_t] = np.arange(len(rows_t))
        tgt_rows = row_of[rows_s]
        hit = tgt_rows >= 0
        corr = np.stack([np.flatnonzero(hit), tgt_rows[hit]], axis=1).astype(np.int32)
    return Pair(src=src, tgt=tgt, transform=transform, corr=corr, protocol=protocol, meta=meta)


def make_real_pair(
    scan_a: np.ndarray,
    pose_a: np.ndarray,
    scan_b: np.ndarray,
    pose_b: np.ndarray,
    rng: np.random.Generator,
    num_points: int = 1024,
    match_radius_ratio: float = 0.02,
) -> Pair:
    """Two real scans with their poses (scan -> common frame): src from A, tgt from B, the true
    transform inv(P_B) @ P_A, both subsampled to ``num_points``; ground truth by mutual nearest
    neighbour under ``match_radius_ratio`` times the source's radius."""
    transform = np.linalg.inv(pose_b) @ pose_a
    src = scan_a[rng.choice(len(scan_a), min(num_points, len(scan_a)), replace=False)]
    tgt = scan_b[rng.choice(len(scan_b), min(num_points, len(scan_b)), replace=False)]
    radius = match_radius_ratio * np.linalg.norm(src - src.mean(0), axis=1).max()
    corr = mutual_nearest(src, tgt, transform, radius)
    meta = {"protocol": "real", "match_radius": float(radius)}
    return Pair(src=src, tgt=tgt, transform=transform, corr=corr, protocol="real", meta=meta)
