"""FPFH features (Rusu et al. 2009) and FPFH + RANSAC through Open3D: the classical matcher
that ``rocnet.baselines`` compares RoCNet with and that ``register`` falls back on where the
network's pose is not reliable (``PoseConfig.fallback``). Clouds are normalised (unit sphere):
the radii are Open3D's tutorial recipe (normals 2 voxels, features 5 voxels, inliers 1.5
voxels) for a voxel of 0.05, chosen once and not tuned on any test set.

    fpfh_ransac(src (N, 3), tgt (M, 3), BaselineParams(), pose) -> (4, 4)
    fpfh_pose(src, tgt, BaselineParams(), pose) -> ((4, 4), share of its matches it fits)
    point_fpfh(points (N, 3), normals (N, 3)) -> (N, 33), the network's FPFH input
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy.spatial import cKDTree

from rocnet.config import PoseConfig
from rocnet.geometry import apply_transform
from rocnet.ransac import refine_with


@dataclass(frozen=True)
class BaselineParams:
    voxel: float = 0.05  # the unit of the radii below, on unit-sphere objects
    icp_threshold: float = 0.2  # plain ICP starts from identity, so it needs a wide basin
    icp_iters: int = 100
    ransac_iters: int = 100_000  # Open3D's defaults: the strongest setting of the baseline
    ransac_confidence: float = 0.999
    seed: int = 0


def cloud(points: np.ndarray, normal_radius: float | None = None):
    """An Open3D point cloud of (N, 3) points (float64), with normals within ``normal_radius``
    (30 neighbours at most) when it is given."""
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64)))
    if normal_radius is not None:
        pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=normal_radius, max_nn=30))
    return pcd


def fpfh(pcd, radius: float):
    """FPFH features (33, N) of a cloud with normals."""
    return o3d.pipelines.registration.compute_fpfh_feature(
        pcd, o3d.geometry.KDTreeSearchParamHybrid(radius=radius, max_nn=100)
    )


def featured(src: np.ndarray, tgt: np.ndarray, p: BaselineParams):
    """Both clouds with normals (2 voxels) and their FPFH features (5 voxels); Open3D seeded."""
    o3d.utility.random.seed(p.seed)
    a, b = cloud(src, 2 * p.voxel), cloud(tgt, 2 * p.voxel)
    return a, b, fpfh(a, 5 * p.voxel), fpfh(b, 5 * p.voxel)


def point_fpfh(
    points: np.ndarray, normals: np.ndarray, radii: tuple[float, float] = (0.15, 0.3)
) -> np.ndarray:
    """The FPFH of each point as the network's input (``ModelConfig.local_features: fpfh``):
    points (N, 3) of a unit-sphere cloud and its sign-fixed normals (N, 3) -> (N, 33) float32.

    ``radii``: the normals' and the features' (``ModelConfig.fpfh_radii``). The normals are
    estimated afresh within the first, and each takes the sign of the one in ``normals`` (Open3D
    orients a re-estimated normal to agree with the one it replaces), so the features follow
    eq. (1)'s sign rule, not the eigen solver's. Each of FPFH's three 11-bin histograms is
    scaled to sum to 1 and square-rooted (the Hellinger map), so that a Euclidean distance
    between two points' features compares their histograms."""
    pcd = cloud(points)
    pcd.normals = o3d.utility.Vector3dVector(np.asarray(normals, np.float64))
    pcd.estimate_normals(o3d.geometry.KDTreeSearchParamHybrid(radius=radii[0], max_nn=30))
    hist = np.asarray(fpfh(pcd, radii[1]).data, np.float64).T.reshape(len(points), 3, 11)
    hist = hist / np.maximum(hist.sum(-1, keepdims=True), 1e-12)
    return np.sqrt(np.clip(hist, 0, None)).reshape(len(points), 33).astype(np.float32)


def found_nothing(t: np.ndarray) -> bool:
    """Whether a (4, 4) transform from Open3D's feature RANSAC is its answer when no hypothesis
    fits: the identity, exactly."""
    return bool(np.array_equal(t, np.eye(4)))


def feature_neighbours(fa, fb, k: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Nearest neighbours in feature space of Open3D features fa (33, N) among fb (33, M) ->
    (the k nearest tgt rows of each src row (N, k), their feature distances (N, k), the src
    rows whose nearest is mutual)."""
    ta, tb = np.asarray(fa.data).T, np.asarray(fb.data).T
    dist, near = cKDTree(tb).query(ta, k=k)
    near, dist = near.reshape(len(ta), k), dist.reshape(len(ta), k)
    _, back = cKDTree(ta).query(tb)
    return near, dist, np.nonzero(back[near[:, 0]] == np.arange(len(ta)))[0]


def fpfh_ransac(
    src: np.ndarray, tgt: np.ndarray, p: BaselineParams, pose: PoseConfig | None = None
) -> np.ndarray:
    """FPFH + mutual-filtered feature matching + Open3D RANSAC, then the refit on each point's
    ``pose.candidates`` nearest features when ``pose.candidate_iters`` (None: no refit).
    -> (4, 4)."""
    return fpfh_pose(src, tgt, p, pose)[0]


def fpfh_pose(
    src: np.ndarray, tgt: np.ndarray, p: BaselineParams, pose: PoseConfig | None = None
) -> tuple[np.ndarray, float]:
    """``fpfh_ransac``'s pose and how far its matches agree with it -> ((4, 4), the share of
    the mutual nearest feature matches (src (N, 33) <-> tgt (M, 33)) whose src point RANSAC's
    consensus moves within its inlier distance (1.5 voxels) of the tgt point; 0 where nothing
    fits). The share is the FPFH counterpart of ``RegistrationResult.match_inlier_ratio``."""
    reg = o3d.pipelines.registration
    a, b, fa, fb = featured(src, tgt, p)
    dist = 1.5 * p.voxel
    result = reg.registration_ransac_based_on_feature_matching(
        a,
        b,
        fa,
        fb,
        True,
        dist,
        reg.TransformationEstimationPointToPoint(False),
        3,
        [
            reg.CorrespondenceCheckerBasedOnEdgeLength(0.9),
            reg.CorrespondenceCheckerBasedOnDistance(dist),
        ],
        reg.RANSACConvergenceCriteria(p.ransac_iters, p.ransac_confidence),
    )
    t = np.asarray(result.transformation)
    if found_nothing(t):
        return t, 0.0
    k = min(pose.candidates, len(tgt)) if pose is not None else 1
    near, _, mutual = feature_neighbours(fa, fb, k)
    moved = apply_transform(src[mutual], t)
    share = np.linalg.norm(moved - tgt[near[mutual, 0]], axis=1) < dist
    share = float(share.mean()) if len(mutual) else 0.0
    if pose is None or not pose.candidate_iters:
        return t, share
    return refine_with(src, tgt, near, t, pose), share
