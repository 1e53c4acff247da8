"""Metrics (paper, section "Metrics" and Table 5).

Rotation errors follow DCP / PRNet: both rotations are turned into Euler angles
(``as_euler('zyx', degrees=True)``) and RMSE / MAE are taken over all N x 3 entries; the same for
translations in metres. Added for users: the isotropic rotation error (the angle of
R_gt^T R_pred), the translation error norm, and registration recall at thresholds.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from rocnet.geometry import (
    apply_transform,
    invert_transform,
    kabsch,
    object_radius,
    rotation_angle_deg,
)

RECALL_THRESHOLDS = ((1.0, 0.01), (5.0, 0.05))  # (degrees, metres)


def euler_zyx_deg(rotation: np.ndarray) -> np.ndarray:
    """(..., 3, 3) -> (..., 3) Euler angles of the DCP convention, degrees."""
    flat = rotation.reshape(-1, 3, 3)
    return Rotation.from_matrix(flat).as_euler("zyx", degrees=True).reshape(*rotation.shape[:-2], 3)


def pair_errors(pred: np.ndarray, gt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Per-pair isotropic errors. pred, gt: (P, 4, 4) -> rotation error in degrees (P,) (the
    angle of R_gt^T R_pred) and translation error norm (P,)."""
    rot = rotation_angle_deg(np.swapaxes(gt[:, :3, :3], 1, 2) @ pred[:, :3, :3])
    return rot, np.linalg.norm(pred[:, :3, 3] - gt[:, :3, 3], axis=1)


def registration_metrics(
    pred: np.ndarray, gt: np.ndarray, thresholds=RECALL_THRESHOLDS
) -> dict[str, float]:
    """Aggregate over pairs. pred, gt: (P, 4, 4) -> the paper's RMSE / MAE of R (degrees, Euler)
    and t, the mean and median isotropic errors, and recall at each (degrees, metres) pair."""
    pred, gt = np.asarray(pred, dtype=np.float64), np.asarray(gt, dtype=np.float64)
    if pred.ndim != 3 or pred.shape != gt.shape or pred.shape[1:] != (4, 4) or len(pred) == 0:
        raise ValueError(f"expected two (P, 4, 4) arrays with P >= 1, got {pred.shape}, {gt.shape}")
    d_euler = euler_zyx_deg(pred[:, :3, :3]) - euler_zyx_deg(gt[:, :3, :3])  # (P, 3)
    d_t = pred[:, :3, 3] - gt[:, :3, 3]  # (P, 3)
    rot, trans = pair_errors(pred, gt)  # (P,), (P,)
    out = {
        "rmse_r": float(np.sqrt(np.mean(d_euler**2))),
        "mae_r": float(np.mean(np.abs(d_euler))),
        "rmse_t": float(np.sqrt(np.mean(d_t**2))),
        "mae_t": float(np.mean(np.abs(d_t))),
        "rot_err_mean": float(rot.mean()),
        "rot_err_median": float(np.median(rot)),
        "trans_err_mean": float(trans.mean()),
        "trans_err_median": float(np.median(trans)),
    }
    for deg, dist in thresholds:
        out[f"recall_{deg:g}deg_{dist:g}"] = float(np.mean((rot < deg) & (trans < dist)))
    return out


def matching_metrics(pred_match: np.ndarray, gt_match: np.ndarray) -> dict[str, float]:
    """Table 5's precision, accuracy, recall and F1 for one or many pairs.

    pred_match, gt_match: (..., N) the tgt index matched to each src point, or -1 (dustbin).
    Precision: correct predicted matches / predicted matches. Recall: correct predicted matches /
    true matches. Accuracy: src points whose prediction (a tgt index or "unmatched") is right.
    """
    pred, gt = np.asarray(pred_match).ravel(), np.asarray(gt_match).ravel()
    if pred.shape != gt.shape:
        raise ValueError(f"pred and gt matches differ in shape: {pred.shape} vs {gt.shape}")
    correct = (pred == gt) & (pred >= 0)
    n_pred, n_gt = int((pred >= 0).sum()), int((gt >= 0).sum())
    precision = correct.sum() / n_pred if n_pred else 0.0
    recall = correct.sum() / n_gt if n_gt else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall > 0 else 0.0
    return {
        "precision": float(precision),
        "accuracy": float(np.mean(pred == gt)) if len(pred) else 0.0,
        "recall": float(recall),
        "f1": float(f1),
    }


def match_inliers(
    src: np.ndarray, tgt: np.ndarray, pose: np.ndarray, matches: np.ndarray, ratio: float
) -> np.ndarray:
    """(K,) bool: which matches (K, 2) put their src point, moved by the true ``pose``, within
    ``ratio`` times src's radius of their tgt point (the same share on any unit)."""
    moved = apply_transform(src[matches[:, 0]], pose)
    return np.linalg.norm(moved - tgt[matches[:, 1]], axis=1) < ratio * object_radius(src)


# Up to symmetry: a symmetric object (a bench, a bookshelf, a vase) has several right poses, and
# the data cannot tell them apart. A pose counts as right up to symmetry when it is within the
# recall thresholds of some pose under which the complete shape overlays itself: its points land
# on the shape within SYMMETRY_TOL of the radius (mean distance) beyond the sampling's own spread.
SYMMETRY_TOL = 0.01


class SelfMaps:
    """The rigid self-maps of a complete shape: its sample split into two halves (even and odd
    rows), the k-d tree of one and the sampling's spread, built once per shape and used for
    every pose asked about it (``nearest``).

    shape: (S, 3) samples of the complete surface.
    """

    def __init__(self, shape: np.ndarray):
        shape = np.asarray(shape, dtype=np.float64)
        self.a, self.b = shape[0::2], shape[1::2]
        if len(self.a) < 3 or len(self.b) < 3:
            raise ValueError(f"a symmetry needs at least 6 shape points, got {len(shape)}")
        self.tree = cKDTree(self.b)
        self.spread = self.tree.query(self.a)[0].mean()
        self.radius = max(object_radius(shape), 1e-12)

    def nearest(self, start: np.ndarray, iters: int = 40) -> tuple[np.ndarray, float]:
        """The self-map nearest to (4, 4) ``start``: point-to-point ICP of one half onto the
        other from ``start`` -> (G (4, 4), excess): the mean distance from G's moved half to
        the other half, minus the identity's (the spread), in radii of the shape. A true
        symmetry has excess ~ 0."""
        g = np.asarray(start, dtype=np.float64)
        for _ in range(iters):
            _, j = self.tree.query(apply_transform(self.a, g))
            new = kabsch(self.a, self.b[j])
            done = np.abs(new - g).max() < 1e-7
            g = new
            if done:
                break
        reach = self.tree.query(apply_transform(self.a, g))[0].mean()
        return g, float((reach - self.spread) / self.radius)


def symmetric_errors(
    pred: np.ndarray, gt: np.ndarray, shape: np.ndarray | SelfMaps, tol: float = SYMMETRY_TOL
) -> tuple[float, float]:
    """The rotation (degrees) and translation errors of ``pred`` (4, 4) against the nearest
    right pose up to the symmetries of ``shape`` (S, 3), the complete object in the source's
    frame, or of its ``SelfMaps`` (built once for many poses): gt @ G, where G is the nearest
    self-map to the error inv(gt) @ pred when its excess is at most ``tol``, when that twin is
    nearer in rotation; else the plain errors (gt itself is always right). The rotation error
    is never above the plain one."""
    pred, gt = np.asarray(pred, np.float64), np.asarray(gt, np.float64)
    rot, trans = pair_errors(pred[None], gt[None])
    maps = shape if isinstance(shape, SelfMaps) else SelfMaps(shape)
    g, excess = maps.nearest(invert_transform(gt) @ pred)
    if excess <= tol:
        s_rot, s_trans = pair_errors(pred[None], (gt @ g)[None])
        if s_rot[0] < rot[0]:
            return float(s_rot[0]), float(s_trans[0])
    return float(rot[0]), float(trans[0])
