"""Pose estimation from matches (paper, section "Pose Estimation"): RANSAC on the K_c best
matches with vectorised 3-point Kabsch hypotheses and a refit on the inliers, and the plain SVD
on all matches that the paper's Table 7 compares against; beyond the paper, a refit of the
RANSAC pose on each point's few most likely partners (``refine_on_candidates``), point to plane
on both clouds' normals by default (``PoseConfig.candidate_fit``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from rocnet.config import PoseConfig
from rocnet.geometry import apply_transform, kabsch, kabsch_triplets, point_to_plane
from rocnet.normals import estimate_normals


@dataclass
class PoseEstimate:
    transform: np.ndarray  # (4, 4), src -> tgt
    inliers: np.ndarray  # (K,) bool
    success: bool
    reason: str = ""
    # What the pose was ranked by where it is not ``inlier_count``: the candidates' support
    # (``PoseConfig.ransac_score="candidates"``, ``candidate_support``).
    score: int | None = None

    @property
    def inlier_count(self) -> int:
        return int(self.inliers.sum())

    @property
    def support(self) -> int:
        """What poses are ranked by: ``score`` where set, else the inliers among the matches."""
        return self.inlier_count if self.score is None else self.score


def _failed(k: int, reason: str) -> PoseEstimate:
    return PoseEstimate(np.eye(4), np.zeros(k, dtype=bool), success=False, reason=reason)


def _non_degenerate(src: np.ndarray, tgt: np.ndarray, eps: float = 1e-6) -> bool:
    """At least three matched points that span a plane in both clouds."""
    return all(np.linalg.matrix_rank(p - p.mean(0), tol=eps) >= 2 for p in (src, tgt))


def svd_pose(src: np.ndarray, tgt: np.ndarray, weights: np.ndarray | None = None) -> PoseEstimate:
    """Weighted Kabsch on every match. src, tgt: (K, 3) matched points."""
    k = len(src)
    if k < 3 or not _non_degenerate(src, tgt):
        return _failed(k, f"too few non-degenerate matches for a pose ({k})")
    return PoseEstimate(kabsch(src, tgt, weights), np.ones(k, dtype=bool), success=True)


def required_iterations(inlier_ratio: float, confidence: float, sample: int = 3) -> float:
    """Hypotheses needed to draw one all-inlier sample with probability ``confidence`` when a
    share ``inlier_ratio`` of the matches are inliers (the usual RANSAC stopping bound)."""
    p = inlier_ratio**sample
    if p <= 0:
        return float("inf")
    if p >= 1:
        return 0.0
    return float(np.log1p(-confidence) / np.log1p(-p))


def candidate_residuals(
    transforms: np.ndarray, points: np.ndarray, partners: np.ndarray
) -> np.ndarray:
    """Squared distance from each moved point to the nearest of its partners, per transform:
    transforms (n, 3, 4) or (n, 4, 4), points (P, 3), partners (P, C, 3) -> (n, P) float32."""
    n, p = len(transforms), len(points)
    h = np.vstack([points.T, np.ones((1, p))]).astype(np.float32)  # (4, P)
    moved = (transforms[:, :3].astype(np.float32).reshape(-1, 4) @ h).reshape(n, 3, p)
    d = moved[..., None] - partners.transpose(2, 0, 1).astype(np.float32)[None]  # (n, 3, P, C)
    return np.einsum("ijkl,ijkl->ikl", d, d).min(-1)


def candidate_support(
    points: np.ndarray, partners: np.ndarray, transform: np.ndarray, threshold: float
) -> int:
    """How many of ``points`` (P, 3), moved by ``transform`` (4, 4), lie within ``threshold``
    of any of their ``partners`` (P, C, 3): the support of a pose in the whole assignment."""
    return int(
        np.count_nonzero(candidate_residuals(transform[None], points, partners) < threshold**2)
    )


def ransac_pose(
    src: np.ndarray,
    tgt: np.ndarray,
    iters: int = 500,
    threshold: float = 0.05,
    seed: int = 0,
    refine: tuple[float, ...] = (),
    max_iters: int | None = None,
    confidence: float = 0.999,
    support: tuple[np.ndarray, np.ndarray] | None = None,
) -> PoseEstimate:
    """RANSAC over 3-point Kabsch hypotheses, drawn and scored in rounds of ``iters``, then a
    refit.

    src, tgt: (K, 3) matched points. Deterministic for a given seed. The best hypothesis has the
    most inliers (residual below ``threshold``), ties broken by the lower truncated residual sum.
    One round is the paper's RANSAC (``max_iters`` None or ``iters``). With ``max_iters`` above
    it, rounds go on until the best inlier share w found so far makes ``confidence`` likely that
    an all-inlier sample was drawn (log(1 - confidence) / log(1 - w^3) hypotheses), or until
    ``max_iters``: pairs whose K_c matches are mostly right stop after one round, low-overlap
    pairs with few right matches draw more. The result is Kabsch refit on the best hypothesis'
    inliers, repeated while the inlier set grows (at most 3x), then refit on the inliers of each
    tighter threshold in ``refine`` (fractions of it).

    With ``support`` = (points (P, 3), partners (P, C, 3)), the hypotheses are drawn from the
    matches as before but ranked by ``candidate_support`` (ties by the truncated residuals of
    the points to their nearest partners); the rounds stop, and the refits run, on the matches'
    inliers of the best of them (no refit where fewer than 3 of the matches are).
    """
    k = len(src)
    if k < 3:
        return _failed(k, f"too few non-degenerate matches for a pose ({k})")
    rng = np.random.default_rng(seed)
    budget = max(iters, max_iters or iters)
    src_h = np.vstack([src.T, np.ones((1, k))]).astype(np.float32)  # (4, K) homogeneous
    tgt32 = tgt.T.astype(np.float32)[None]  # (1, 3, K)
    best_key, drawn = (-1, 0.0), 0
    while drawn < budget:
        n = min(iters, budget - drawn)
        # Three distinct indices per hypothesis: i, i + a, i + a + b (mod K), a, b >= 1, a + b < K.
        first = rng.integers(0, k, size=n)
        a = rng.integers(1, k - 1, size=n) if k > 3 else np.ones(n, dtype=np.int64)
        b = 1 + (rng.integers(0, k - 1 - a) if k > 3 else np.zeros(n, dtype=np.int64))
        idx = np.stack([first, first + a, first + a + b], axis=1) % k  # (n, 3)
        hypotheses, valid = kabsch_triplets(src[idx], tgt[idx])  # (n, 4, 4), (n,)
        drawn += n
        if valid.any():
            # Scoring is the hot loop: float32, squared distances.
            h32 = hypotheses[:, :3].astype(np.float32)  # (n, 3, 4)
            moved = (h32.reshape(-1, 4) @ src_h).reshape(n, 3, k) - tgt32  # residuals (n, 3, K)
            sq = np.einsum("ijk,ijk->ik", moved, moved)  # (n, K)
            inlier = sq < threshold**2
            rank = sq if support is None else candidate_residuals(h32, *support)  # (n, K or P)
            count = np.where(valid, np.count_nonzero(rank < threshold**2, axis=1), -1)
            tied = np.flatnonzero(count == count.max())
            cost = np.minimum(rank[tied], threshold**2).sum(1)  # MSAC-style tie break
            i = tied[np.argmin(cost)]
            key = (int(count[i]), -float(cost.min()))
            if key > best_key:
                best_key, transform, mask = key, hypotheses[i], inlier[i]
        if best_key[0] >= 0 and drawn >= required_iterations(mask.sum() / k, confidence):
            break
    if best_key[0] < 0:
        return _failed(k, f"too few non-degenerate matches for a pose (all {k} collinear)")
    if mask.sum() < 3:
        if support is not None:  # the candidates' pose, too few matches to refit it on
            return PoseEstimate(transform, mask, success=True)
        return _failed(k, f"no hypothesis has 3 inliers under {threshold}")
    for _ in range(3):
        refit = kabsch(src[mask], tgt[mask])
        new_mask = np.linalg.norm(apply_transform(src, refit) - tgt, axis=-1) < threshold
        if new_mask.sum() < mask.sum():
            break
        transform, grown = refit, new_mask.sum() > mask.sum()
        mask = new_mask
        if not grown:
            break
    # Polish (beyond the paper): refit on the inliers of ever tighter thresholds, given as
    # fractions of ``threshold``, while at least 8 remain. Neighbours of the true match that
    # pass the loose threshold bias the fit by about a degree; this removes most of that.
    for fraction in refine:
        tight = (
            np.linalg.norm(apply_transform(src, transform) - tgt, axis=-1) < fraction * threshold
        )
        if tight.sum() < 8:
            break
        transform = kabsch(src[tight], tgt[tight])
    return PoseEstimate(transform, mask, success=True)


def refine_on_candidates(
    src: np.ndarray,
    tgt: np.ndarray,
    candidates: np.ndarray,
    transform: np.ndarray,
    threshold: float,
    iters: int,
    fractions: tuple[float, ...] = (),
    min_pairs: int = 8,
    normals: np.ndarray | None = None,
    src_normals: np.ndarray | None = None,
) -> np.ndarray:
    """Refit a pose on the candidates of every src point, not just the K_c matches (beyond the
    paper).

    src (N, 3), tgt (M, 3); candidates (N, C): the C most likely tgt rows of each src row (the
    network's assignment, or a descriptor's nearest neighbours); transform (4, 4) src -> tgt.
    Each of ``iters`` rounds pairs every src point with whichever of its candidates lies nearest
    under the current pose, keeps the pairs closer than ``threshold`` and refits Kabsch on them;
    the rounds stop early once the pairs no longer change. Then one refit at each tighter
    threshold of ``fractions`` (fractions of ``threshold``). A refit that would rest on fewer
    than ``min_pairs`` pairs is not made. Like ICP, but a point may only pair with a partner its
    descriptor chose, not with whatever lies nearest, and it needs no whole cloud. With tgt's
    ``normals`` (M, 3), each refit is point-to-plane (``geometry.point_to_plane``) instead of
    Kabsch; with ``src_normals`` (N, 3) as well, on the plane of both: the pair's two normals
    averaged, src's turned by the current pose and flipped to tgt's side (the symmetric
    objective of Rusinkiewicz 2019, with the normal held fixed in each step). -> (4, 4)
    """
    if len(src) == 0 or candidates.size == 0:
        return transform
    partners = tgt[candidates]  # (N, C, 3)
    rows = np.arange(len(src))

    def nearest(transform: np.ndarray, limit: float) -> np.ndarray:
        """(N,) the nearest candidate's column of each src row under ``transform``, -1 where
        it is farther than ``limit``."""
        dist = np.linalg.norm(apply_transform(src, transform)[:, None] - partners, axis=-1)
        best = dist.argmin(1)
        return np.where(dist[rows, best] < limit, best, -1)

    def refit(pick: np.ndarray, transform: np.ndarray) -> np.ndarray:
        near = pick >= 0
        chosen = candidates[rows[near], pick[near]]
        if normals is None:
            return kabsch(src[near], tgt[chosen])
        plane = normals[chosen]
        if src_normals is not None:
            turned = src_normals[near] @ transform[:3, :3].T
            turned *= np.where((turned * plane).sum(1) < 0, -1.0, 1.0)[:, None]
            plane = plane + turned
            plane /= np.maximum(np.linalg.norm(plane, axis=1, keepdims=True), 1e-12)
        return point_to_plane(src[near], tgt[chosen], plane, transform)

    last = None
    for _ in range(iters):
        pick = nearest(transform, threshold)
        if (pick >= 0).sum() < min_pairs or (last is not None and np.array_equal(pick, last)):
            break
        transform, last = refit(pick, transform), pick
    for fraction in fractions:
        pick = nearest(transform, fraction * threshold)
        if (pick >= 0).sum() < min_pairs:
            break
        transform = refit(pick, transform)
    return transform


def ransac_with(
    src: np.ndarray,
    tgt: np.ndarray,
    pose: PoseConfig,
    support: tuple[np.ndarray, np.ndarray] | None = None,
) -> PoseEstimate:
    """``ransac_pose`` with the iterations, threshold, seed and refits of a PoseConfig (and its
    ``support`` to rank by, where given)."""
    return ransac_pose(
        src,
        tgt,
        pose.ransac_iters,
        pose.inlier_threshold,
        pose.seed,
        pose.refine,
        max_iters=pose.ransac_max_iters,
        confidence=pose.ransac_confidence,
        support=support,
    )


def refine_with(
    src: np.ndarray,
    tgt: np.ndarray,
    candidates: np.ndarray,
    transform: np.ndarray,
    pose: PoseConfig,
) -> np.ndarray:
    """``refine_on_candidates`` with the threshold, rounds, refits and fit of a PoseConfig; the
    normals are PCA normals within ``icp_normal_radius`` of the clouds given."""
    fit = pose.candidate_fit
    return refine_on_candidates(
        src,
        tgt,
        candidates,
        transform,
        pose.candidate_threshold,
        pose.candidate_iters,
        pose.refine,
        normals=None if fit == "point" else estimate_normals(tgt, pose.icp_normal_radius),
        src_normals=estimate_normals(src, pose.icp_normal_radius) if fit == "symmetric" else None,
    )
