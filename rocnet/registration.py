"""``register``: two point clouds in, a rigid transform out, with everything in between.

voxel grid -> subsample -> normalise -> PCA normals -> RoCNet -> mutual max -> top K_c
-> RANSAC (or SVD) -> refit on candidates -> optional ICP -> back to the input frames.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import open3d as o3d
import torch
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from rocnet.config import ModelConfig, PoseConfig
from rocnet.fpfh import BaselineParams, cloud, found_nothing, fpfh_pose
from rocnet.geometry import (
    apply_transform,
    collinear,
    compose,
    make_transform,
    object_radius,
    similarity,
)
from rocnet.io import validate_cloud
from rocnet.matching import mutual_max
from rocnet.model import RoCNet
from rocnet.normals import estimate_normals
from rocnet.precision import autocast, resolve_device
from rocnet.pretrained import load_pretrained
from rocnet.ransac import PoseEstimate, candidate_support, ransac_with, refine_with, svd_pose


@dataclass
class RegistrationResult:
    """What ``register`` returns. Indices refer to rows of the arrays passed in."""

    transform: np.ndarray  # (4, 4), maps src into the tgt frame (identity when no pose)
    success: bool  # a pose was found and passed PoseConfig's min_fitness / min_match_inliers
    reason: str  # why it failed (no pose, or which quality test), empty on success
    src_indices: np.ndarray  # (K,) matched src points, best score first
    tgt_indices: np.ndarray  # (K,)
    scores: np.ndarray  # (K,) matching probabilities
    inliers: np.ndarray  # (K,) bool, the RANSAC inliers
    timings: dict[str, float] = field(default_factory=dict)  # seconds per stage
    scale: float = 1.0  # the normalisation factor that was applied to both clouds
    # Quality of the final transform, as Open3D's evaluate_registration defines it, on the whole
    # clouds (voxel grid of ``voxel_ratio``) at ``inlier_threshold`` (unit-sphere frame):
    fitness: float = 0.0  # share of src points with a tgt point within the threshold
    inlier_rmse: float = 0.0  # RMS distance of those pairs, in the input's units
    threshold: float = 0.0  # that threshold in the input's units
    pose_found: bool = False  # RANSAC found a pose (``success`` also judges its quality)
    network_pass: int = 1  # the network pass whose matches and pose these are (PoseConfig.passes)
    # the orientations of src the network ran on: 1, or 24 where rotation_search searched
    orientations: int = 1
    # whose pose ``transform`` is: "rocnet", or "fpfh" where PoseConfig.fallback's fitted better
    # (the matches above stay the network's)
    pose_source: str = "rocnet"
    # where the fallback ran: the share of FPFH's own matches that fit its pose (its gate,
    # ``fallback_min_match_inliers``); None where it did not run
    fallback_match_inliers: float | None = None

    @property
    def match_inlier_ratio(self) -> float:
        """Share of the K_c matches that RANSAC kept as inliers."""
        return float(self.inliers.mean()) if len(self.inliers) else 0.0

    @property
    def num_matches(self) -> int:
        return len(self.src_indices)

    @property
    def inlier_count(self) -> int:
        return int(self.inliers.sum())

    def to_dict(self) -> dict:
        """JSON-ready summary (the matches as lists)."""
        return {
            "transform": self.transform.tolist(),
            "success": self.success,
            "reason": self.reason,
            "pose_found": self.pose_found,
            "num_matches": self.num_matches,
            "inlier_count": self.inlier_count,
            "matches": np.stack([self.src_indices, self.tgt_indices], 1).tolist(),
            "scores": self.scores.round(6).tolist(),
            "timings": {k: round(v, 6) for k, v in self.timings.items()},
            "scale": self.scale,
            "fitness": round(self.fitness, 6),
            "inlier_rmse": self.inlier_rmse,
            "threshold": self.threshold,
            "match_inlier_ratio": round(self.match_inlier_ratio, 6),
            "network_pass": self.network_pass,
            "orientations": self.orientations,
            "pose_source": self.pose_source,
            "fallback_match_inliers": self.fallback_match_inliers,
        }


def _subsample(n: int, size: int, rng: np.random.Generator) -> np.ndarray:
    """Indices of a uniform random subset (sorted), the sampling the training data uses."""
    return np.arange(n) if n <= size else np.sort(rng.choice(n, size=size, replace=False))


def voxel_subset(points: np.ndarray, voxel: float, rng: np.random.Generator) -> np.ndarray:
    """Indices (sorted) of one random point per occupied cell of a ``voxel`` grid: an even
    density, whatever the scanner's (dense near it, sparse far away and at grazing angles)."""
    order = rng.permutation(len(points))
    keys = np.floor(points[order] / voxel).astype(np.int64)
    _, first = np.unique(keys, axis=0, return_index=True)
    return np.sort(order[first])


def even_subsample(
    points: np.ndarray, voxel: float, size: int, rng: np.random.Generator
) -> np.ndarray:
    """Indices of at most ``size`` points: a voxel grid first (when the cloud is larger than
    ``size`` and ``voxel`` > 0), then a uniform random subset of what it kept."""
    keep = np.arange(len(points))
    if voxel > 0 and len(points) > size:
        keep = voxel_subset(points, voxel, rng)
    return keep[_subsample(len(keep), size, rng)]


def normaliser(src: np.ndarray, tgt: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
    """Centre each cloud on its centroid and scale both by the one factor that puts src in the
    unit sphere (the scale of ModelNet40 objects). Returns the two (4, 4) similarity maps and
    the scale. A transform T' between the normalised clouds maps back to
    ``inv(N_tgt) @ T' @ N_src``, which is rigid because both maps share the scale."""
    cs, ct = src.mean(0), tgt.mean(0)
    scale = 1.0 / max(object_radius(src), 1e-12)
    return similarity(scale, -cs), similarity(scale, -ct), scale


@dataclass
class Prepared:
    """Two clouds as the network sees them: normalised, with their PCA normals."""

    src: np.ndarray  # (N, 3)
    tgt: np.ndarray  # (M, 3)
    src_normals: np.ndarray  # (N, 3)
    tgt_normals: np.ndarray  # (M, 3)
    to_src: np.ndarray  # (4, 4) the normalisation applied to src
    to_tgt: np.ndarray  # (4, 4)
    scale: float

    def tensors(self, like: torch.Tensor | None = None) -> dict[str, torch.Tensor]:
        """The network's keyword inputs, batch of one, on ``like``'s device and dtype."""
        dtype = like.dtype if like is not None else torch.float32
        device = like.device if like is not None else "cpu"
        names = ("src", "tgt", "src_normals", "tgt_normals")
        return {
            k: torch.as_tensor(getattr(self, k), dtype=dtype, device=device)[None] for k in names
        }


def prepare(
    src: np.ndarray,
    tgt: np.ndarray,
    cfg: ModelConfig,
    normalize: bool = True,
    dense: tuple[np.ndarray, np.ndarray] | None = None,
) -> Prepared:
    """Normalise (optional) and estimate normals (eq. 1). Training and ``register`` both use
    this, so the network sees at test time what it saw in training. With ``dense`` (denser
    clouds holding src and tgt, same frames), each normal is the PCA of the dense cloud around
    the point instead of the subsample's (``PoseConfig.normals="dense"``)."""
    to_src, to_tgt, scale = normaliser(src, tgt) if normalize else (np.eye(4), np.eye(4), 1.0)
    xs, xt = apply_transform(src, to_src), apply_transform(tgt, to_tgt)
    if dense is None:
        ns = estimate_normals(xs, cfg.normal_radius, cfg.normal_max_nn)
        nt = estimate_normals(xt, cfg.normal_radius, cfg.normal_max_nn)
    else:
        ns, nt = (
            normals_at(x, apply_transform(d, t), cfg)
            for x, d, t in ((xs, dense[0], to_src), (xt, dense[1], to_tgt))
        )
    return Prepared(
        src=xs,
        tgt=xt,
        src_normals=ns,
        tgt_normals=nt,
        to_src=to_src,
        to_tgt=to_tgt,
        scale=scale,
    )


def normals_at(points: np.ndarray, dense: np.ndarray, cfg: ModelConfig) -> np.ndarray:
    """The PCA normals of the denser cloud ``dense`` (M, 3), each taken at the dense point
    nearest to a row of ``points`` (N, 3): (N, 3)."""
    _, rows = cKDTree(dense).query(points)
    return estimate_normals(dense, cfg.normal_radius, cfg.normal_max_nn)[rows]


def top_matches(match: np.ndarray, score: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
    """The K_c best mutual matches: match (N,) tgt index or -1, score (N,) -> src rows, tgt rows,
    best score first."""
    rows = np.flatnonzero(match >= 0)
    rows = rows[np.argsort(-score[rows], kind="stable")][:k]
    return rows, match[rows]


def select_matches(
    log_assignment: torch.Tensor, k: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The matches that enter pose estimation, from one (1, N+1, M+1) assignment: the paper's
    mutual max (dustbins included), best K_c first. When the dustbins leave fewer than K_c
    (low overlap, real scans: the network may send nearly every point to a dustbin), the free
    slots go to mutual best matches among real points, by probability, after the paper's.
    -> src rows, tgt rows, probabilities."""
    match, score = mutual_max(log_assignment)
    match, score = match[0].cpu().numpy(), score[0].float().cpu().numpy()
    rows, cols = top_matches(match, score, k)
    if len(rows) < k:
        extra, extra_score = mutual_max(log_assignment, dustbins=False)
        extra, extra_score = extra[0].cpu().numpy(), extra_score[0].float().cpu().numpy()
        extra[rows] = -1  # already taken
        more_rows, more_cols = top_matches(extra, extra_score, k - len(rows))
        score = np.where(match >= 0, score, extra_score)
        rows, cols = np.concatenate([rows, more_rows]), np.concatenate([cols, more_cols])
    return rows, cols, score[rows]


def candidates_of(log_assignment: torch.Tensor, c: int) -> np.ndarray:
    """(N, C) the C most likely tgt rows of each src row of one (1, N+1, M+1) assignment, best
    first, dustbins left out."""
    real = log_assignment[0, :-1, :-1]
    return real.topk(min(c, real.shape[1]), dim=1).indices.cpu().numpy()


def pose_from_assignment(
    log_assignment: torch.Tensor, src: np.ndarray, tgt: np.ndarray, pose: PoseConfig
) -> tuple[np.ndarray, np.ndarray, np.ndarray, PoseEstimate]:
    """Section "Pose Estimation" on one (1, N+1, M+1) assignment of src (N, 3) to tgt (M, 3):
    the K_c best matches (``select_matches``), RANSAC on them (or the SVD of all of them), its
    hypotheses ranked by their inliers or by every point's candidates (``ransac_score``), and
    the RANSAC pose refit on every point's candidates (``PoseConfig.candidate_iters``; the
    estimate keeps RANSAC's inliers). -> src rows, tgt rows, probabilities, estimate"""
    rows, cols, scores = select_matches(log_assignment, pose.top_k)
    if pose.estimator == "svd":
        return rows, cols, scores, svd_pose(src[rows], tgt[cols])
    candidates = candidates_of(log_assignment, pose.candidates)
    support = (src, tgt[candidates]) if pose.ransac_score == "candidates" else None
    est = ransac_with(src[rows], tgt[cols], pose, support)
    if est.success and pose.candidate_iters:
        est.transform = refine_with(src, tgt, candidates, est.transform, pose)
    if est.success and support is not None:
        est.score = candidate_support(*support, est.transform, pose.inlier_threshold)
    return rows, cols, scores, est


def whole_clouds(src: np.ndarray, tgt: np.ndarray, pose: PoseConfig):
    """Both whole clouds (normalised frame) thinned by the voxel grid of ``voxel_ratio``, as
    Open3D point clouds: what ICP and the quality measures work on. -> (src, tgt)"""
    rng = np.random.default_rng(pose.seed)
    if pose.voxel_ratio > 0:
        src = src[voxel_subset(src, pose.voxel_ratio, rng)]
        tgt = tgt[voxel_subset(tgt, pose.voxel_ratio, rng)]
    return cloud(src), cloud(tgt)


def quality(clouds, transform: np.ndarray, pose: PoseConfig) -> tuple[float, float]:
    """Open3D's fitness and inlier RMSE of ``transform`` at ``inlier_threshold`` on the
    ``whole_clouds`` pair -> (fitness, inlier_rmse)."""
    a, b = clouds
    result = o3d.pipelines.registration.evaluate_registration(
        a, b, pose.inlier_threshold, np.asarray(transform, np.float64)
    )
    return float(result.fitness), float(result.inlier_rmse)


def icp_refine(src: np.ndarray, tgt: np.ndarray, init: np.ndarray, pose: PoseConfig) -> np.ndarray:
    """Point-to-plane ICP from ``init`` on whole clouds (normalised frame: src in the unit
    sphere), the one refinement of every method here (RoCNet + ICP, FPFH + RANSAC + ICP).

    Both clouds are thinned by the voxel grid of ``register`` (``voxel_ratio``); the target's
    normals are the PCA normals of eq. (1) within ``icp_normal_radius`` (128 neighbours at most);
    the correspondence threshold runs through ``icp_schedule`` (fractions of ``icp_threshold``;
    one stage by default), each stage until fitness and RMSE change by less than 1e-6 or
    ``icp_iters``. src (N, 3), tgt (M, 3), init (4, 4) -> (4, 4)."""
    return icp_on(whole_clouds(src, tgt, pose), init, pose)


def icp_on(clouds, init: np.ndarray, pose: PoseConfig) -> np.ndarray:
    """``icp_refine`` on a ``whole_clouds`` pair already thinned (``register`` shares it with
    ``quality``)."""
    reg = o3d.pipelines.registration
    a, b = clouds
    normals = estimate_normals(np.asarray(b.points), pose.icp_normal_radius, 128)
    b.normals = o3d.utility.Vector3dVector(normals.astype(np.float64))
    transform = np.asarray(init, np.float64)
    for fraction in pose.icp_schedule:
        result = reg.registration_icp(
            a,
            b,
            pose.icp_threshold * fraction,
            transform,
            reg.TransformationEstimationPointToPlane(),
            reg.ICPConvergenceCriteria(1e-6, 1e-6, pose.icp_iters),
        )
        if len(result.correspondence_set) < 3:  # nothing within this threshold: keep the last
            break
        transform = np.asarray(result.transformation)
    return transform


def judge(fitness: float, match_inliers: float | None, pose: PoseConfig) -> str:
    """Why a found pose is not reliable under ``pose``'s thresholds, or "" when it is
    (``match_inliers`` None: a pose not from the network's matches, judged by fitness alone)."""
    if fitness < pose.min_fitness:
        return f"fitness {fitness:.3f} below min_fitness {pose.min_fitness:g}"
    if match_inliers is not None and match_inliers < pose.min_match_inliers:
        return (
            f"{match_inliers:.3f} of the matches are inliers, below min_match_inliers "
            f"{pose.min_match_inliers:g}"
        )
    return ""


def network_inputs(
    src: np.ndarray, tgt: np.ndarray, cfg: ModelConfig, pose: PoseConfig
) -> tuple[Prepared, np.ndarray, np.ndarray]:
    """Step 1 of ``register`` on validated clouds src (N, 3) and tgt (M, 3): the voxel-grid
    subsample of each to ``pose.num_points``, normalised, with PCA normals (eq. 1). -> (the
    prepared pair, the src rows kept (n,), the tgt rows kept (m,))."""
    rng = np.random.default_rng(pose.seed)
    voxel = pose.voxel_ratio * object_radius(src)
    idx_s = even_subsample(src, voxel, pose.num_points, rng)
    idx_t = even_subsample(tgt, voxel, pose.num_points, rng)
    dense = None
    if pose.normals == "dense":  # normals of the voxel-thinned whole clouds (issue 14, item 4)
        grid = np.random.default_rng(pose.seed + 1)
        dense = tuple(c[voxel_subset(c, voxel, grid)] if voxel > 0 else c for c in (src, tgt))
    return prepare(src[idx_s], tgt[idx_t], cfg, pose.normalize, dense), idx_s, idx_t


@functools.cache
def trial_rotations() -> np.ndarray:
    """The orientations ``rotation_search`` tries src in: (24, 3, 3), the rotations of a cube,
    the identity first (built once, read-only)."""
    cube = Rotation.create_group("O").as_matrix()
    first = np.argmin(np.abs(cube - np.eye(3)).sum((1, 2)))
    trials = np.concatenate([cube[first : first + 1], np.delete(cube, first, axis=0)])
    trials.flags.writeable = False
    return trials


@dataclass
class NetworkPass:
    """One network pass of ``register`` (normalised frames): src moved by ``start`` (4, 4), the
    K_c matches of the network's assignment (src rows, tgt rows, probabilities) and the pose
    estimate of moved src -> tgt."""

    start: np.ndarray
    rows: np.ndarray
    cols: np.ndarray
    scores: np.ndarray
    estimate: PoseEstimate

    @property
    def support(self) -> tuple[bool, int]:
        """What trials and passes are ranked by: a pose at all, then its RANSAC inliers (or its
        candidates' support, ``PoseConfig.ransac_score``)."""
        return self.estimate.success, self.estimate.support

    @property
    def inlier_share(self) -> float:
        """The share of its K_c matches that are RANSAC inliers (what ``rotation_gate`` tests)."""
        return self.estimate.inlier_count / max(len(self.rows), 1)

    @property
    def transform(self) -> np.ndarray:
        """(4, 4) the pose found for the unmoved src."""
        return compose(self.estimate.transform, self.start)


def match_and_pose(
    model: RoCNet, prep: Prepared, start: np.ndarray, pose: PoseConfig, timings
) -> NetworkPass:
    """The network on (src moved by ``start`` (4, 4), tgt), its K_c best matches and a pose for
    them; adds to ``timings``' "network" and "pose"."""
    t = time.perf_counter()
    like = next(model.parameters())
    xs = apply_transform(prep.src, start)
    inputs = prep.tensors(like=like)
    inputs["src"] = torch.as_tensor(xs, dtype=like.dtype, device=like.device)[None]
    inputs["src_normals"] = inputs["src_normals"] @ torch.as_tensor(start[:3, :3].T).to(like)
    with torch.inference_mode(), autocast(pose.precision, like.device):
        out = model(**inputs)
    timings["network"] += time.perf_counter() - t
    t = time.perf_counter()
    found = NetworkPass(start, *pose_from_assignment(out["log_assignment"], xs, prep.tgt, pose))
    timings["pose"] += time.perf_counter() - t
    return found


def passes(
    model: RoCNet, prep: Prepared, pose: PoseConfig, timings
) -> tuple[NetworkPass, int, int]:
    """The network passes of ``register``: the network on src as given, then, up to
    ``pose.passes - 1`` times, again on src moved by the pose so far, kept while its RANSAC has
    at least as many inliers (RANSAC only: the SVD ablation gets the paper's one pass).

    With ``rotation_search``, where ``search_wanted`` (the gate), src is also tried in the other
    23 trial orientations. When the first pass of most support among them has more than the
    unturned first pass, it gets its own later passes, and its pose replaces the unturned one
    only when ``search_keeps`` (the margin). -> (the pass kept, its number, 1 for the first,
    the orientations of src tried: 1 or 24)"""
    first = match_and_pose(model, prep, np.eye(4), pose, timings)
    best, kept = passes_from(model, prep, first, pose, timings)
    if not (pose.rotation_search and search_wanted(best, pose)):
        return best, kept, 1
    tried = len(trial_rotations())
    turned = searched_passes(model, prep, first, pose, timings)
    if turned is not None and search_keeps(best, turned[0], pose):
        return (*turned, tried)
    return best, kept, tried


def searched_passes(
    model: RoCNet, prep: Prepared, first: NetworkPass, pose: PoseConfig, timings
) -> tuple[NetworkPass, int] | None:
    """``rotation_search``'s trials: the first pass on src in each of the other 23 trial
    orientations; the one of most support (the first of them on a tie) gets its later passes
    when it has more support than ``first``, the unturned first pass. -> (its pass kept, that
    pass's number), or None (a tie keeps src as given)."""
    trials = (make_transform(q, np.zeros(3)) for q in trial_rotations()[1:])
    turned = max(
        (match_and_pose(model, prep, q, pose, timings) for q in trials), key=lambda f: f.support
    )
    if turned.support <= first.support:
        return None
    return passes_from(model, prep, turned, pose, timings)


def search_wanted(best: NetworkPass, pose: PoseConfig) -> bool:
    """Whether ``rotation_search`` runs after the passes on src as given ended at ``best``: when
    they found no pose, or the share of its K_c matches that are RANSAC inliers is below
    ``pose.rotation_gate`` (1: always)."""
    gate = pose.rotation_gate
    return gate >= 1 or not best.estimate.success or best.inlier_share < gate


def search_keeps(best: NetworkPass, turned: NetworkPass, pose: PoseConfig) -> bool:
    """``rotation_search``'s rule: whether the pass ``turned``, from a searched orientation,
    replaces ``best``, from src as given: when ``best`` found no pose, or ``turned`` has more
    than ``pose.rotation_margin`` times its RANSAC inliers (its support: ``NetworkPass``)."""
    return not best.estimate.success or (
        turned.estimate.support > pose.rotation_margin * best.estimate.support
    )


def passes_from(
    model: RoCNet, prep: Prepared, best: NetworkPass, pose: PoseConfig, timings
) -> tuple[NetworkPass, int]:
    """``passes`` after its first pass ``best``: the later ones, kept while their RANSAC inliers
    do not fall. -> (the pass kept, its number)"""
    kept = 1
    for n in range(2, (pose.passes if pose.estimator == "ransac" else 1) + 1):
        if not best.estimate.success:
            break
        again = match_and_pose(model, prep, best.transform, pose, timings)
        if again.support < best.support:
            break
        best, kept = again, n
    return best, kept


def register(
    src,
    tgt,
    model: RoCNet | str | Path | None = None,
    pose: PoseConfig | None = None,
    names: tuple[str, str] = ("src", "tgt"),
    **overrides,
) -> RegistrationResult:
    """Register ``src`` (N, 3) onto ``tgt`` (M, 3) with a RoCNet model (or a checkpoint path;
    None: the pretrained weights shipped with the package, which it says once on stderr).

    ``pose`` holds the pose-estimation settings (RANSAC, ICP, subsampling, normalisation);
    keyword ``overrides`` replace single fields of it, e.g. ``register(a, b, m, icp=True)``.
    Invalid input raises ValueError naming ``names[0]`` or ``names[1]``. Too few matches for a
    pose gives a result with ``success=False``, the identity transform and the reason.
    """
    t0 = time.perf_counter()
    try:
        pose = dataclasses.replace(pose or PoseConfig(), **overrides)
    except TypeError:
        known = sorted(f.name for f in dataclasses.fields(PoseConfig))
        raise ValueError(
            f"register: unknown option(s) {sorted(overrides)}; known: {known}"
        ) from None
    if model is None:
        model = load_pretrained()
    if isinstance(model, str | Path):
        model = RoCNet.from_checkpoint(model)
    if not isinstance(model, RoCNet):
        raise ValueError(
            f"model: expected a RoCNet or a checkpoint path, got {type(model).__name__}"
        )
    device = resolve_device(pose.device)
    if next(model.parameters()).device != device:
        model.to(device)  # in place: later calls with this model find it there
    cfg = model.config
    need = max(cfg.dgcnn_k, 3)
    src = validate_cloud(src, names[0], min_points=need)
    tgt = validate_cloud(tgt, names[1], min_points=need)
    timings: dict[str, float] = {}

    # 1. Subsample, normalise, PCA normals (eq. 1).
    prep, idx_s, idx_t = network_inputs(src, tgt, cfg, pose)
    timings["prepare"] = time.perf_counter() - t0

    # 2. The network, then mutual max and the K_c best matches; 3. a pose from them
    # (normalised frames), over the trial orientations and network passes: T' = T_pass start.
    timings["network"] = timings["pose"] = 0.0
    found, kept, orientations = passes(model, prep, pose, timings)
    rows, cols, scores, est = found.rows, found.cols, found.scores, found.estimate
    transform, fitness, rmse, clouds = found.transform, 0.0, 0.0, None
    t = time.perf_counter()
    if est.success or pose.fallback != "none":  # the whole clouds (normalised), thinned once
        clouds = whole_clouds(
            apply_transform(src, prep.to_src), apply_transform(tgt, prep.to_tgt), pose
        )
    if est.success:  # ICP and the quality measures on them
        if pose.icp:
            transform = icp_on(clouds, transform, pose)
            timings["icp"] = time.perf_counter() - t
            t = time.perf_counter()
        fitness, rmse = quality(clouds, transform, pose)
        timings["quality"] = time.perf_counter() - t

    # 4. Back to the input frames: T = N_tgt^-1 T' N_src (the scales cancel).
    transform = (
        compose(np.linalg.inv(prep.to_tgt), transform, prep.to_src) if est.success else np.eye(4)
    )
    timings["total"] = time.perf_counter() - t0
    result = RegistrationResult(
        transform=transform,
        success=est.success,
        reason=est.reason,
        pose_found=est.success,
        src_indices=idx_s[rows],
        tgt_indices=idx_t[cols],
        scores=scores,
        inliers=est.inliers,
        timings=timings,
        scale=prep.scale,
        fitness=fitness,
        inlier_rmse=rmse / prep.scale,
        threshold=pose.inlier_threshold / prep.scale,
        network_pass=kept,
        orientations=orientations,
    )
    if result.pose_found:  # a pose: is it reliable?
        result.reason = judge(result.fitness, result.match_inlier_ratio, pose)
        result.success = not result.reason
    if not result.success and pose.fallback == "fpfh":
        fall_back(result, prep, clouds, pose)
        result.timings["total"] = time.perf_counter() - t0
    return result


def fall_back(result: RegistrationResult, prep: Prepared, clouds, pose: PoseConfig) -> None:
    """``PoseConfig.fallback="fpfh"`` on a result that is not reliable: FPFH + RANSAC on the
    network's subsampled clouds (``prep``), ICP where ``pose.icp``, its fitness on the
    ``whole_clouds`` as the network's pose's; ``result`` takes that pose where it fits better
    and at least ``fallback_min_match_inliers`` of FPFH's own matches fit it. Not on collinear
    clouds, where no pose is determined (the network's RANSAC says so)."""
    t = time.perf_counter()
    if collinear(prep.src) or collinear(prep.tgt):
        return
    found, share = fpfh_pose(prep.src, prep.tgt, BaselineParams(seed=pose.seed), pose)
    result.fallback_match_inliers = share
    if not found_nothing(found) and share >= pose.fallback_min_match_inliers:
        if pose.icp:
            found = icp_on(clouds, found, pose)
        fitness, rmse = quality(clouds, found, pose)
        if fitness > result.fitness:
            result.transform = compose(np.linalg.inv(prep.to_tgt), found, prep.to_src)
            result.fitness, result.inlier_rmse = fitness, rmse / prep.scale
            result.pose_found, result.pose_source = True, "fpfh"
            result.reason = judge(fitness, None, pose)
            result.success = not result.reason
    result.timings["fallback"] = time.perf_counter() - t
