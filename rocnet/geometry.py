"""Rigid transforms as pure functions. A ``transform`` is 4x4 and maps src into tgt:
``tgt ~ R @ src + t``. ``apply_transform`` works on numpy arrays and torch tensors alike.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation


def make_transform(rotation: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """(3, 3), (3,) -> (4, 4)."""
    transform = np.eye(4)
    transform[:3, :3] = rotation
    transform[:3, 3] = translation
    return transform


def apply_transform(points, transform):
    """points: (..., N, 3), transform: (..., 4, 4) -> (..., N, 3). numpy or torch."""
    rotation = transform[..., :3, :3]
    translation = transform[..., None, :3, 3]
    return points @ rotation.swapaxes(-1, -2) + translation


def invert_transform(transform: np.ndarray) -> np.ndarray:
    """Exact inverse of a rigid (4, 4) transform: (R^T, -R^T t)."""
    rotation = transform[:3, :3]
    return make_transform(rotation.T, -rotation.T @ transform[:3, 3])


def compose(*transforms: np.ndarray) -> np.ndarray:
    """compose(A, B) applies B first, then A (the matrix product A @ B)."""
    out = np.eye(4)
    for t in transforms:
        out = out @ t
    return out


def similarity(scale: float, translation: np.ndarray) -> np.ndarray:
    """(4, 4) map x -> scale * (x + translation), used to normalise clouds."""
    out = np.eye(4) * scale
    out[3, 3] = 1.0
    out[:3, 3] = scale * np.asarray(translation)
    return out


def object_radius(points: np.ndarray) -> float:
    """The largest distance of a point from the centroid (1 for ModelNet40-scaled objects)."""
    return float(np.linalg.norm(points - points.mean(0), axis=1).max())


def unit_sphere(points: np.ndarray) -> np.ndarray:
    """(P, 3) centred on the centroid and scaled so the furthest point is at 1, as ModelNet40
    and the generated shapes are: the units the synthetic protocols' parameters are in."""
    points = points - points.mean(0)
    return points / np.linalg.norm(points, axis=1).max()


def collinear(points: np.ndarray, tol: float = 1e-6) -> bool:
    """Whether (N, 3) points lie on one line (to ``tol`` of their spread): no rigid pose
    between two such clouds is determined, the turn about the line being free."""
    s = np.linalg.svd(points - points.mean(0), compute_uv=False)
    return bool(s[1] <= tol * s[0])


def random_pose(
    rng: np.random.Generator, max_angle_deg: float = 45.0, max_translation: float = 0.5
) -> np.ndarray:
    """The ModelNet40 protocol of DCP / PRNet: Euler angles U[0, max_angle] about each axis
    (extrinsic zyx, R = Rx Ry Rz) and a translation U[-max_t, max_t] per axis."""
    angles = rng.uniform(0.0, max_angle_deg, size=3)  # (z, y, x)
    rotation = Rotation.from_euler("zyx", angles, degrees=True).as_matrix()
    translation = rng.uniform(-max_translation, max_translation, size=3)
    return make_transform(rotation, translation)


def random_turn(rng: np.random.Generator, max_angle_deg: float) -> np.ndarray:
    """A (3, 3) rotation about a uniformly random axis by an angle U[0, max_angle_deg]: the
    view change between two range scans, which each come in their own sensor's frame."""
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.radians(rng.uniform(0.0, max_angle_deg))
    return Rotation.from_rotvec(angle * axis).as_matrix()


def turn_cloud(
    points: np.ndarray, pose: np.ndarray, rotation: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """(N, 3) target ``points`` turned by (3, 3) ``rotation`` about their centroid, and the
    (4, 4) ``pose`` (src -> target) that follows: (turned points, new pose)."""
    centre = points.mean(0)
    turn = make_transform(rotation, centre - rotation @ centre)
    return apply_transform(points, turn), turn @ pose


def kabsch(src: np.ndarray, tgt: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Weighted Procrustes: the rigid (4, 4) transform minimising sum w |R src + t - tgt|^2.

    src, tgt: (K, 3) matched points, weights: (K,) non-negative. Needs K >= 3 and a
    non-degenerate configuration; the reflection case is fixed by the determinant sign.
    """
    return kabsch_batch(src[None], tgt[None], None if weights is None else weights[None])[0]


def _skew(v: np.ndarray) -> np.ndarray:
    """(3,) -> the (3, 3) matrix [v]x with [v]x u = v x u."""
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def point_to_plane(
    src: np.ndarray,
    tgt: np.ndarray,
    normals: np.ndarray,
    transform: np.ndarray,
    point_weight: float = 0.02,
    steps: int = 3,
) -> np.ndarray:
    """Refine ``transform`` (4, 4) on fixed pairs src (K, 3) -> tgt (K, 3), with tgt's unit
    ``normals`` (K, 3; their sign does not matter): Gauss-Newton on
    sum ((R p + t - q) . n)^2 + point_weight |R p + t - q|^2, the rotation linearised about the
    current pose, ``steps`` times. The point-to-plane term lets a point slide along the surface
    it lies on, so two independent samples of one surface, whose points never coincide, fit
    without the pull of their in-plane offsets; the small point-to-point term keeps planar or
    cylindrical pairs, which leave a slide free, well posed; a motion no pair constrains (all
    points on one line) is left as it was. -> (4, 4)"""
    out = np.asarray(transform, np.float64).copy()
    normals = np.asarray(normals, np.float64)
    for _ in range(steps):
        p = apply_transform(src, out)
        d = p - tgt  # (K, 3)
        # A small rotation w and translation t move p by w x p + t, so the plane residual
        # changes by [p x n, n] . (w, t) and the point residual by [-[p]x, I] (w, t).
        plane = np.concatenate([np.cross(p, normals), normals], axis=1)  # (K, 6)
        r = (d * normals).sum(1)  # (K,)
        s, ps = p.sum(0), p.T @ p
        hess = plane.T @ plane
        hess[:3, :3] += point_weight * ((p * p).sum() * np.eye(3) - ps)
        hess[:3, 3:] += point_weight * _skew(s)
        hess[3:, :3] -= point_weight * _skew(s)
        hess[3:, 3:] += point_weight * len(p) * np.eye(3)
        grad = -plane.T @ r
        grad[:3] -= point_weight * np.cross(p, d).sum(0)
        grad[3:] -= point_weight * d.sum(0)
        x = np.linalg.lstsq(hess, grad, rcond=None)[0]  # min-norm where a motion is free
        step = make_transform(Rotation.from_rotvec(x[:3]).as_matrix(), x[3:])
        out = step @ out
    return out


def kabsch_batch(src: np.ndarray, tgt: np.ndarray, weights: np.ndarray | None = None) -> np.ndarray:
    """Batched Kabsch. src, tgt: (B, K, 3), weights: (B, K) -> (B, 4, 4)."""
    if weights is None:
        weights = np.ones(src.shape[:2])
    w = weights / np.maximum(weights.sum(-1, keepdims=True), 1e-12)  # (B, K)
    src_c = np.einsum("bk,bkd->bd", w, src)
    tgt_c = np.einsum("bk,bkd->bd", w, tgt)
    cov = np.einsum("bk,bki,bkj->bij", w, src - src_c[:, None], tgt - tgt_c[:, None])  # (B,3,3)
    u, _, vt = np.linalg.svd(cov)
    d = np.sign(np.linalg.det(vt.swapaxes(-1, -2) @ u.swapaxes(-1, -2)))
    d[d == 0] = 1.0
    fix = np.ones((len(src), 3))
    fix[:, 2] = d
    rotation = vt.swapaxes(-1, -2) @ (fix[:, :, None] * u.swapaxes(-1, -2))
    out = np.tile(np.eye(4), (len(src), 1, 1))
    out[:, :3, :3] = rotation
    out[:, :3, 3] = tgt_c - np.einsum("bij,bj->bi", rotation, src_c)
    return out


def kabsch_triplets(src: np.ndarray, tgt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Closed-form Kabsch for point triplets, the minimal sample of RANSAC.

    src, tgt: (B, 3, 3) -> transforms (B, 4, 4) and a validity mask (B,) that is False for
    near-collinear triplets. Three centred points span a plane, so the optimal rotation maps the
    src triangle's normal onto the tgt's and, inside the plane, is the 2D Procrustes angle
    atan2(sum a x b, sum a . b). That equals ``kabsch_batch`` (for triangles of the same
    orientation, which the true matches are) without a batched SVD.
    """
    b = len(src)
    # Components as contiguous rows: pts[k, c] is coordinate c of the k-th point, (2B,).
    pts = np.ascontiguousarray(np.concatenate([src, tgt]).transpose(1, 2, 0))  # (3, 3, 2B)
    centre = pts.mean(0)  # (3, 2B)
    p = pts - centre
    normal = _cross(p[1] - p[0], p[2] - p[0])  # (3, 2B)
    area = np.sqrt((normal * normal).sum(0))
    n = normal / np.maximum(area, 1e-300)
    u = p[0] / np.maximum(np.sqrt((p[0] * p[0]).sum(0)), 1e-300)
    v = _cross(n, u)
    pu, pv = (p * u).sum(1), (p * v).sum(1)  # in-plane coordinates of each point: (3, 2B)
    sin = (pu[:, :b] * pv[:, b:] - pv[:, :b] * pu[:, b:]).sum(0)
    cos = (pu[:, :b] * pu[:, b:] + pv[:, :b] * pv[:, b:]).sum(0)
    norm = np.maximum(np.hypot(sin, cos), 1e-300)
    c, s = cos / norm, sin / norm
    # R = F_t Rz(theta) F_s^T with frames F = [u, v, n]: a sum of three outer products.
    col_u = c * u[:, b:] + s * v[:, b:]
    col_v = c * v[:, b:] - s * u[:, b:]
    rotation = (
        col_u[:, None] * u[None, :, :b]
        + col_v[:, None] * v[None, :, :b]
        + n[:, None, b:] * n[None, :, :b]
    )  # (3, 3, B)
    translation = centre[:, b:] - (rotation * centre[None, :, :b]).sum(1)  # (3, B)
    out = np.zeros((b, 4, 4))
    out[:, :3, :3] = rotation.transpose(2, 0, 1)
    out[:, :3, 3] = translation.T
    out[:, 3, 3] = 1.0
    scale = np.abs(p).max((0, 1))
    valid = (area[:b] > 1e-6 * scale[:b] ** 2) & (area[b:] > 1e-6 * scale[b:] ** 2)
    return out, valid


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Cross product of (3, B) component arrays."""
    return np.stack(
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
    )


def rotation_angle_deg(rotation: np.ndarray) -> np.ndarray:
    """Angle of (..., 3, 3) rotations, in degrees."""
    cos = (np.trace(rotation, axis1=-2, axis2=-1) - 1.0) / 2.0
    return np.degrees(np.arccos(np.clip(cos, -1.0, 1.0)))


def sample_surface(
    vertices: np.ndarray, triangles: np.ndarray, n: int, rng: np.random.Generator
) -> np.ndarray:
    """n points uniformly on a triangle mesh's surface (triangles chosen by area).

    vertices: (V, 3), triangles: (F, 3) int -> (n, 3). Deterministic for a given ``rng``.
    """
    tri = vertices[triangles]  # (F, 3, 3)
    area = 0.5 * np.linalg.norm(np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]), axis=1)
    total = area.sum()
    if not np.isfinite(total) or total <= 0:
        raise ValueError("mesh has no surface area to sample")
    face = rng.choice(len(tri), size=n, p=area / total)
    u, v = rng.random((2, n))
    flip = u + v > 1
    u, v = np.where(flip, 1 - u, u), np.where(flip, 1 - v, v)
    t = tri[face]
    return t[:, 0] + u[:, None] * (t[:, 1] - t[:, 0]) + v[:, None] * (t[:, 2] - t[:, 0])


def scan_overlap(
    a: np.ndarray, b: np.ndarray, radius_ratio: float = 0.02, size: int = 16384
) -> float:
    """How much of the surface two scans (N, 3) and (M, 3), in one frame, share: the larger of
    the two shares of a scan's points with a point of the other within r, as virtual_scan's
    |V1 & V2| / min(|V1|, |V2|). r is ``radius_ratio`` times ``a``'s radius, or twice the
    scans' median point spacing where that is larger (sparse scans). Each scan is thinned to at
    most ``size`` points first (a fixed draw, so the figure is reproducible)."""
    fixed = np.random.default_rng(0)
    a, b = (c[fixed.permutation(len(c))[:size]] if len(c) > size else c for c in (a, b))
    trees = cKDTree(a), cKDTree(b)
    spacing = max(
        float(np.median(t.query(c, k=2)[0][:, 1])) for t, c in zip(trees, (a, b), strict=True)
    )
    r = max(radius_ratio * object_radius(a), 2 * spacing)
    near_a = trees[1].query(a, distance_upper_bound=r)[0] < r
    near_b = trees[0].query(b, distance_upper_bound=r)[0] < r
    return float(max(near_a.mean(), near_b.mean()))
