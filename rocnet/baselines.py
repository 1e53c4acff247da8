"""The classical registration methods users would otherwise pick, through Open3D: ICP, FPFH
features with RANSAC (optionally refined by ICP) and with Fast Global Registration.

FPFH + RANSAC gets the refit that RoCNet's RANSAC pose gets (``PoseConfig.candidate_iters``),
on each point's nearest FPFH features in the other cloud: one refinement for every method.

The feature-based methods see the clouds as ``register`` does: centred, and scaled by one factor
that puts src into the unit sphere (``rocnet.registration.normaliser``), so one set of radii fits
any input unit; the transform is mapped back to the input frames. Plain ICP is only scaled, not
centred: it starts from the identity of the input frames, as in the paper's comparison (DCP,
PRNet); a centroid-initialised ICP would be a different method. FPFH and its radii:
``rocnet.fpfh``.

    classical_register(src, tgt, "fpfh_ransac") -> BaselineResult(transform, success, reason)
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d

from rocnet.config import PoseConfig
from rocnet.fpfh import BaselineParams, cloud, featured, found_nothing, fpfh_ransac
from rocnet.geometry import apply_transform, compose, similarity
from rocnet.registration import icp_refine, normaliser

BASELINES = ("icp", "fpfh_ransac", "fpfh_ransac_icp", "fpfh_fgr")


@dataclass
class BaselineResult:
    transform: np.ndarray  # (4, 4) src -> tgt, in the input frames
    success: bool
    reason: str = ""


def icp_point_to_point(src: np.ndarray, tgt: np.ndarray, p: BaselineParams) -> np.ndarray:
    """Open3D point-to-point ICP from the identity. src (N, 3), tgt (M, 3) -> (4, 4)."""
    reg = o3d.pipelines.registration
    result = reg.registration_icp(
        cloud(src),
        cloud(tgt),
        p.icp_threshold,
        np.eye(4),
        reg.TransformationEstimationPointToPoint(),
        reg.ICPConvergenceCriteria(max_iteration=p.icp_iters),
    )
    return np.asarray(result.transformation)


def fpfh_fgr(src: np.ndarray, tgt: np.ndarray, p: BaselineParams) -> np.ndarray:
    """FPFH + Fast Global Registration (Zhou et al. 2016). -> (4, 4)."""
    reg = o3d.pipelines.registration
    a, b, fa, fb = featured(src, tgt, p)
    option = reg.FastGlobalRegistrationOption(maximum_correspondence_distance=1.5 * p.voxel)
    result = reg.registration_fgr_based_on_feature_matching(a, b, fa, fb, option)
    return np.asarray(result.transformation)


def classical_register(
    src: np.ndarray,
    tgt: np.ndarray,
    method: str,
    params: BaselineParams | None = None,
    pose: PoseConfig | None = None,
) -> BaselineResult:
    """Register src (N, 3) onto tgt (M, 3) with one of BASELINES. ``pose`` holds the refit and
    ICP settings that the FPFH + RANSAC methods share with RoCNet."""
    if method not in BASELINES:
        raise ValueError(f"unknown baseline {method!r}; known: {', '.join(BASELINES)}")
    p, pose = params or BaselineParams(), pose or PoseConfig()
    src, tgt = np.asarray(src, np.float64), np.asarray(tgt, np.float64)
    if len(src) < 3 or len(tgt) < 3:
        return BaselineResult(np.eye(4), False, "fewer than 3 points")
    to_src, to_tgt, scale = normaliser(src, tgt)
    if method == "icp":  # one scale for both, no centring: identity stays the identity
        to_src = to_tgt = similarity(scale, np.zeros(3))
    xs, xt = apply_transform(src, to_src), apply_transform(tgt, to_tgt)
    if method == "icp":
        t = icp_point_to_point(xs, xt, p)
    elif method == "fpfh_fgr":
        t = fpfh_fgr(xs, xt, p)
    else:
        t = fpfh_ransac(xs, xt, p, pose)
        if method == "fpfh_ransac_icp":
            t = icp_refine(xs, xt, t, pose)
    if not np.all(np.isfinite(t)):
        return BaselineResult(np.eye(4), False, "non-finite transform")
    if method != "icp" and found_nothing(t):
        return BaselineResult(np.eye(4), False, "no consensus")
    return BaselineResult(compose(np.linalg.inv(to_tgt), t, to_src), True)
