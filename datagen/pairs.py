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
- ``virtual_scan``: what two range scans of the object look like (``virtual_scan_pair``): each
  cloud is the surface seen from one camera (hidden point removal), the cameras 20 to 120
  degrees apart, each view sampled from its own half of the source points with a scanner's
  density (falling with depth, thinning at grazing angles), noise along the view ray and a few
  outliers; ground truth by mutual nearest neighbours.
- ``virtual_scan_low_overlap``: two virtual scans, each then cut by its own random plane to
  ``keep_ratio`` of its points, as ``low_overlap`` cuts whole clouds: a scanner whose field of
  view holds only part of the object, and what ``real_low_overlap`` does to real scans.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from rocnet.geometry import (
    apply_transform,
    object_radius,
    random_pose,
    random_turn,
    scan_overlap,
    turn_cloud,
)

PROTOCOLS = (
    "clean",
    "partial",
    "partial_noise",
    "independent",
    "low_overlap",
    "low_overlap_independent",
    "virtual_scan",
    "virtual_scan_low_overlap",
)


# "real": a pair of real scans of one object with their true poses (``make_real_pair``);
# "real_low_overlap": the same pair with each cloud then cut by its own random plane to
# ``keep_ratio``, as ``low_overlap_independent`` cuts synthetic ones.
REAL_PROTOCOLS = ("real", "real_low_overlap")
ALL_PROTOCOLS = (*PROTOCOLS, *REAL_PROTOCOLS)


SCAN_DENSITIES = ("scanner", "even")  # ProtocolParams.scan_density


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
    # virtual_scan: two cameras looking at the object's centre from camera_distance radii, their
    # directions view_angle_min..view_angle_max degrees apart (about 90% to 30% overlap).
    view_angle_min: float = 20.0
    view_angle_max: float = 120.0
    camera_distance: tuple[float, ...] = (1.8, 3.5)  # in object radii, drawn per camera
    scan_noise: float = 0.005  # sigma of the range noise along the view ray (radius units)
    grazing_deg: float = 80.0  # surface seen more obliquely than this is not returned
    # How a view's returns are spread over what its camera sees: "scanner", dense near the camera
    # and facing it (cos(incidence) / depth^2); "even", uniform over the visible surface (what
    # register()'s voxel grid makes of a dense real scan before its 1,024-point subset).
    scan_density: str = "scanner"
    outlier_ratio: float = 0.02  # share of a view replaced by points uniform in its bounds
    min_overlap: float = 0.3  # camera pairs seeing less in common are drawn again (10 tries)
    # After the pose, the target turned about its centroid by up to turn_deg degrees about a
    # random axis (rocnet.geometry.random_turn): real scans come each in its own sensor's frame,
    # so their relative rotation holds the view change as well as the pose. 0: none.
    turn_deg: float = 0.0

    def __post_init__(self) -> None:
        if not 0 <= self.turn_deg <= 180:
            raise ValueError(f"params.turn_deg must be in [0, 180] degrees, got {self.turn_deg}")
        if not 0 < self.keep_ratio <= 1:
            raise ValueError(f"params.keep_ratio must be in (0, 1], got {self.keep_ratio}")
        if self.num_points < 1 or self.partial_points < 1:
            raise ValueError("params.num_points and params.partial_points must be >= 1")
        if self.scan_density not in SCAN_DENSITIES:
            raise ValueError(
                f"params.scan_density: unknown {self.scan_density!r}; "
                f"known: {', '.join(SCAN_DENSITIES)}"
            )


PARTIAL_PROTOCOLS = ("partial", "partial_noise", "independent")


def check_params(protocols: Iterable[str], p: ProtocolParams) -> None:
    """Refuse ``p`` where one of ``protocols`` cannot use it, naming the keys: a partial crop
    keeps ``partial_points`` of ``num_points``."""
    partial = [name for name in protocols if name in PARTIAL_PROTOCOLS]
    if partial and p.partial_points > p.num_points:
        raise ValueError(
            f"params.partial_points ({p.partial_points}) must be at most params.num_points "
            f"({p.num_points}) for protocol {', '.join(partial)}"
        )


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


def plane_cuts(
    clouds: Sequence[np.ndarray], keeps: Sequence[int], rng: np.random.Generator
) -> tuple[list[np.ndarray], list[list[float]]]:
    """Cut each cloud (N_i, 3) by its own random plane (``plane_crop``) to ``keeps[i]`` points.
    Returns the kept indices into each cloud, sorted, and the planes' normals as ``meta``
    records them (``crop_normals``). All directions are drawn before any cut."""
    normals = [_random_direction(rng) for _ in clouds]
    kept = [plane_crop(c, n, k) for c, n, k in zip(clouds, normals, keeps, strict=True)]
    return kept, [n.round(6).tolist() for n in normals]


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
    check_params([protocol], p)
    return turn_pair(_protocol_pair(points, protocol, rng, p), rng, p.turn_deg)


def turn_pair(pair: Pair, rng: np.random.Generator, turn_deg: float) -> Pair:
    """The pair with its target turned about its centroid by U[0, turn_deg] degrees about a
    random axis, and the transform turned with it (the matches stay); unchanged for 0."""
    if turn_deg > 0:
        tgt, pair.transform = turn_cloud(pair.tgt, pair.transform, random_turn(rng, turn_deg))
        pair.tgt = tgt.astype(pair.tgt.dtype)
        pair.meta["turn_deg"] = turn_deg
    return pair


def _protocol_pair(
    points: np.ndarray, protocol: str, rng: np.random.Generator, p: ProtocolParams
) -> Pair:
    if protocol == "virtual_scan":
        return virtual_scan_pair(points, rng, p)
    if protocol == "virtual_scan_low_overlap":
        return virtual_scan_pair(points, rng, p, keep_ratio=p.keep_ratio)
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
        (keep_s, keep_t), meta["crop_normals"] = plane_cuts((src, tgt), (keep, keep), rng)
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
    max_angle_deg: float = 0.0,
    max_translation: float = 0.0,
    keep_ratio: float = 1.0,
) -> Pair:
    """Two real scans with their poses (scan -> common frame): src from A, tgt from B moved by
    a random pose (up to ``max_angle_deg`` per axis and ``max_translation`` times the source's
    radius; none by default), the true transform ``T_random @ inv(P_B) @ P_A``, both subsampled
    to ``num_points``; ground truth by mutual nearest neighbour under ``match_radius_ratio``
    times the source's radius. With ``keep_ratio`` < 1 (protocol ``real_low_overlap``) each
    cloud is then cut by its own random plane to that share of its points, and
    ``meta["kept_overlap"]`` is what the two cut clouds share (``scan_overlap``)."""
    src = scan_a[rng.choice(len(scan_a), min(num_points, len(scan_a)), replace=False)]
    tgt = scan_b[rng.choice(len(scan_b), min(num_points, len(scan_b)), replace=False)]
    radius = object_radius(src)
    moved = random_pose(rng, max_angle_deg, max_translation * radius)
    tgt = apply_transform(tgt, moved)
    transform = moved @ np.linalg.inv(pose_b) @ pose_a
    protocol, meta = "real", {}
    if keep_ratio < 1:
        protocol = "real_low_overlap"
        keeps = [int(round(keep_ratio * len(c))) for c in (src, tgt)]
        (i_s, i_t), meta["crop_normals"] = plane_cuts((src, tgt), keeps, rng)
        src, tgt = src[i_s], tgt[i_t]
        meta["kept_overlap"] = round(scan_overlap(apply_transform(src, transform), tgt), 4)
    corr = mutual_nearest(src, tgt, transform, match_radius_ratio * radius)
    meta |= {"protocol": protocol, "match_radius": float(match_radius_ratio * radius)}
    return Pair(src=src, tgt=tgt, transform=transform, corr=corr, protocol=protocol, meta=meta)


# -- virtual scans ------------------------------------------------------------------------------


def _rotate_away(direction: np.ndarray, angle_deg: float, rng: np.random.Generator) -> np.ndarray:
    """A unit vector ``angle_deg`` from ``direction``, about a random perpendicular axis."""
    axis = np.cross(direction, _random_direction(rng))
    axis /= np.linalg.norm(axis)
    return Rotation.from_rotvec(np.deg2rad(angle_deg) * axis).apply(direction)


def visible(points: np.ndarray, camera: np.ndarray) -> np.ndarray:
    """Indices (sorted) of the points a camera at ``camera`` sees: Open3D's hidden point
    removal (Katz et al. 2007) with the radius its documentation uses (100x the distance)."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
    radius = 100.0 * np.linalg.norm(camera - points.mean(0))
    _, index = cloud.hidden_point_removal(camera.astype(np.float64), radius)
    return np.sort(np.asarray(index, dtype=np.int64))


def surface_normals(points: np.ndarray, k: int = 16) -> np.ndarray:
    """(P, 3) unoriented PCA normals of a dense sample, for incidence angles."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points.astype(np.float64)))
    cloud.estimate_normals(o3d.geometry.KDTreeSearchParamKNN(k))
    return np.asarray(cloud.normals)


def scan_view(
    points: np.ndarray,
    normals: np.ndarray,
    seen: np.ndarray,
    camera: np.ndarray,
    count: int,
    rng: np.random.Generator,
    p: ProtocolParams,
) -> np.ndarray:
    """``count`` returns of a range scanner at ``camera`` among the ``seen`` points: drawn with a
    density that falls with the squared depth and with the cosine of the incidence angle
    (``scan_density`` "scanner"; "even": uniform), none beyond ``grazing_deg``, moved by noise
    along the view ray, a share replaced by outliers."""
    pts = points[seen]
    ray = pts - camera
    depth = np.linalg.norm(ray, axis=1)
    ray /= depth[:, None]
    cos = np.abs(np.einsum("ij,ij->i", ray, normals[seen]))
    density = cos / depth**2 if p.scan_density == "scanner" else np.ones(len(pts))
    weight = np.where(cos > np.cos(np.deg2rad(p.grazing_deg)), density, 0.0)
    if np.count_nonzero(weight) < count:
        raise ValueError(f"a view sees {np.count_nonzero(weight)} points, {count} needed")
    pick = rng.choice(len(pts), size=count, replace=False, p=weight / weight.sum())
    noise = np.clip(rng.normal(0.0, p.scan_noise, count), -5 * p.scan_noise, 5 * p.scan_noise)
    out = pts[pick] + noise[:, None] * ray[pick]
    outliers = rng.random(count) < p.outlier_ratio
    lo, hi = out.min(0), out.max(0)
    out[outliers] = rng.uniform(lo, hi, size=(int(outliers.sum()), 3))
    return out


def virtual_scan_pair(
    points: np.ndarray, rng: np.random.Generator, p: ProtocolParams, keep_ratio: float = 1.0
) -> Pair:
    """Two virtual range scans of one object (``points``: a dense (P, 3) surface sample).

    The object's points are split into two random halves, one per view, so no point of src
    coincides with one of tgt (independent sampling, as two real scans). Each view keeps what
    its camera sees of the whole sample (so the halves share one notion of visibility) and
    draws ``num_points`` of its half from it (``scan_view``). Camera pairs that share less than
    ``min_overlap`` are drawn again. ``meta["overlap"]`` is the share of the surface seen by
    both cameras, |V1 & V2| / min(|V1|, |V2|) over the dense sample.

    With ``keep_ratio`` < 1 (protocol ``virtual_scan_low_overlap``) each view draws
    ``num_points / keep_ratio`` returns and is then cut by its own random plane to
    ``num_points`` (``plane_cuts``); ``meta["kept_overlap"]`` is what the two cut views share
    (``scan_overlap``).
    """
    if not 0 < keep_ratio <= 1:
        raise ValueError(f"keep_ratio must be in (0, 1], got {keep_ratio}")
    count = int(np.ceil(p.num_points / keep_ratio))
    protocol = "virtual_scan" if keep_ratio == 1 else "virtual_scan_low_overlap"
    if len(points) < 4 * count:
        raise ValueError(f"shape has {len(points)} points, protocol {protocol} needs {4 * count}")
    points = np.asarray(points, dtype=np.float64)
    centre = points.mean(0)
    radius = object_radius(points)
    normals = surface_normals(points)
    half = rng.permutation(len(points)) < len(points) // 2  # True: src's half
    for _ in range(10):
        d1 = _random_direction(rng)
        angle = rng.uniform(p.view_angle_min, p.view_angle_max)
        d2 = _rotate_away(d1, angle, rng)
        lo, hi = p.camera_distance
        cams = [centre + radius * rng.uniform(lo, hi) * d for d in (d1, d2)]
        seen = [visible(points, c) for c in cams]
        overlap = len(np.intersect1d(*seen)) / max(1, min(len(s) for s in seen))
        if overlap < p.min_overlap:
            continue
        try:
            views = [
                scan_view(points, normals, s[half[s] == own], c, count, rng, p)
                for s, c, own in zip(seen, cams, (True, False), strict=True)
            ]
        except ValueError:  # a camera that sees too little of its half: draw the pair again
            continue
        break
    else:
        raise ValueError(
            f"no camera pair with overlap >= {p.min_overlap} and {count} visible "
            "points per view in 10 draws"
        )
    meta: dict = {}
    if keep_ratio < 1:
        kept, meta["crop_normals"] = plane_cuts(views, [p.num_points] * len(views), rng)
        views = [v[i] for v, i in zip(views, kept, strict=True)]
        meta["kept_overlap"] = round(scan_overlap(*views), 4)
    transform = random_pose(rng, p.max_angle_deg, p.max_translation)
    src, tgt = views[0], apply_transform(views[1], transform)
    corr = mutual_nearest(src, tgt, transform, p.match_radius * radius)
    meta |= {
        "protocol": protocol,
        "view_angle_deg": round(float(angle), 3),
        "overlap": round(float(overlap), 4),
        "cameras": [np.round(c, 6).tolist() for c in cams],
        "scan_noise": p.scan_noise,
        "outlier_ratio": p.outlier_ratio,
        "match_radius": p.match_radius * float(radius),
    }
    return Pair(src=src, tgt=tgt, transform=transform, corr=corr, protocol=protocol, meta=meta)
