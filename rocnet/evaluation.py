"""Evaluation: one test pair through every method, and the per-method, per-protocol metrics
(paper, sections "Metrics" and "Ablation study").

    rows = evaluate_pair(pair, ("rocnet", "icp"), models={"rocnet": net})  # one row per method
    table = aggregate(all_rows)  # {protocol: {method: metrics}}

A failed registration (too few matches, degenerate input, no consensus) is a row with
``success=False``, its reason, and the identity transform: it enters the error metrics as the
identity, it is never dropped. ``success`` there means that a pose was found; the model's rows
also carry its quality (``fitness``, ``inlier_rmse``, ``match_inlier_ratio``) and ``reliable``,
``register()``'s own verdict under PoseConfig's ``min_fitness`` and ``min_match_inliers``,
the ``network_pass`` whose pose it kept, and the ``pose_source`` ("fpfh" where
``register()``'s FPFH fallback gave the pose; the ``rocnet_alone`` methods turn it off).
"""

from __future__ import annotations

import time
from collections import defaultdict
from dataclasses import dataclass, field

import numpy as np

from rocnet.baselines import BASELINES, BaselineParams, classical_register
from rocnet.config import PoseConfig
from rocnet.geometry import apply_transform, object_radius, rotation_angle_deg, scan_overlap
from rocnet.metrics import (
    SelfMaps,
    match_inliers,
    pair_errors,
    registration_metrics,
    symmetric_errors,
)
from rocnet.ransac import ransac_with
from rocnet.registration import register

# RoCNet as ``register()`` runs it (its FPFH fallback where the network's pose is not reliable,
# PoseConfig.fallback), refined by ICP; the network's pose alone (the paper's RANSAC), without
# and with ICP; SVD on all K_c matches (Table 7, alone too); the current champion, evaluated
# next to a candidate; and the oracle (ground-truth matches into the same RANSAC), which checks
# the metric path end to end.
METHOD_OPTIONS = {
    "rocnet": {},
    "rocnet_icp": {"icp": True},
    "rocnet_alone": {"fallback": "none"},
    "rocnet_alone_icp": {"fallback": "none", "icp": True},
    "rocnet_svd": {"estimator": "svd", "fallback": "none"},
}
MODEL_METHODS = (*METHOD_OPTIONS, "champion")
METHODS = (*MODEL_METHODS, *BASELINES, "oracle")
DEFAULT_METHODS = ("rocnet", *BASELINES)


@dataclass
class EvalPair:
    """One test pair: src (N, 3) and tgt (M, 3), the true src -> tgt pose, the true matches."""

    id: str
    protocol: str
    src: np.ndarray
    tgt: np.ndarray
    pose: np.ndarray  # (4, 4)
    corr: np.ndarray  # (K, 2) int (src row, tgt row); may be empty where unknown
    meta: dict = field(default_factory=dict)
    # (S, 3) samples of the complete object in src's frame, for the errors up to symmetry
    # (``metrics.symmetric_errors``); None where the whole object is unknown (real scans).
    shape: np.ndarray | None = None


# A K_c match is an inlier when its src point, moved by the true pose, lands within this share
# of the object's radius of its tgt point; the relative recalls scale translations the same way.
INLIER_RATIO = 0.05
RELATIVE_RECALLS = ((5.0, 0.05), (1.0, 0.01))  # (degrees, share of the object's radius)


def inlier_ratio(pair: EvalPair, matches: np.ndarray, ratio: float = INLIER_RATIO) -> float:
    """Share of the matches (K, 2) whose src point, under the true pose, lies within ``ratio``
    times the object's radius of its tgt point."""
    return float(np.mean(match_inliers(pair.src, pair.tgt, pair.pose, matches, ratio)))


def within(group: list[dict], prefix: str, deg: float, dist: float) -> np.ndarray:
    """(P,) bool: which rows (of ``pairs.csv``, numbers or their text) are right within ``deg``
    degrees and ``dist`` radii, under the plain errors (``prefix=""``: ``rot_err``,
    ``trans_err``) or those up to symmetry (``"sym_"``)."""
    rot = np.array([float(r[prefix + "rot_err"]) for r in group])
    trans = np.array(
        [float(r[prefix + "trans_err"]) / max(float(r.get("radius", 1.0)), 1e-12) for r in group]
    )
    return (rot < deg) & (trans < dist)


def relative_recalls(group: list[dict], symmetric: bool = False) -> dict[str, float]:
    """Registration recall with the translation error measured in object radii, so that a
    scan in metres is judged as a unit-sphere object is: keys ``recall_5deg_0.05r`` etc.
    ``symmetric``: recall up to symmetry, keys ``recall_5deg_0.05r_sym`` etc.: a pair counts
    when it is within the thresholds under the true pose or under its symmetric twin
    (``sym_rot_err``, ``sym_trans_err``)."""
    out = {}
    for deg, dist in RELATIVE_RECALLS:
        right = within(group, "", deg, dist)
        if symmetric:
            right |= within(group, "sym_", deg, dist)
        out[f"recall_{deg:g}deg_{dist:g}r{'_sym' if symmetric else ''}"] = float(np.mean(right))
    return out


# Bins of the true rotation angle (degrees) for ``recall_by_rotation``: how far a method
# reaches beyond the rotations it was trained on (real scans differ by their view change).
ROTATION_BINS = (0.0, 30.0, 60.0, 90.0, 180.0)
# Bins of a pair's overlap (``geometry.scan_overlap`` under the true pose) for
# ``recall_by_overlap``: where a method stops as the two clouds share less.
OVERLAP_BINS = (0.0, 0.2, 0.4, 0.6, 0.8, 1.0)

Binned = dict[str, dict[str, dict[str, tuple[float, int]]]]


def bin_index(value: float, edges) -> int:
    """The bin of ``value`` on ``edges`` (0 .. len(edges) - 2): values below the first edge fall in
    the first bin, and the last bin holds its upper edge (and anything above it) too."""
    return min(max(int(np.searchsorted(edges, value, side="right")) - 1, 0), len(edges) - 2)


def bin_label(edges, b: int) -> str:
    """Bin ``b``'s name, "[lo, hi)", or "[lo, hi]" for the last bin."""
    return f"[{edges[b]:g}, {edges[b + 1]:g}{']' if b == len(edges) - 2 else ')'}"


def true_overlap(pair: EvalPair) -> float | None:
    """What the two clouds share under the true pose (``geometry.scan_overlap`` of the moved
    source and the target), or None for a degenerate pair (under 2 points in a cloud)."""
    if min(len(pair.src), len(pair.tgt)) < 2:
        return None
    return scan_overlap(apply_transform(pair.src, pair.pose), pair.tgt)


def recall_by(rows: list[dict], key: str, edges: tuple[float, ...]) -> Binned:
    """Rows -> {protocol: {method: {"[lo, hi)": (recall (5 deg, 0.05r), pairs)}}}, the pairs
    binned by ``row[key]`` on ``edges`` (the last bin holds its upper edge too); rows without
    ``key`` and empty bins are left out."""
    deg, dist = RELATIVE_RECALLS[0]
    recall = f"recall_{deg:g}deg_{dist:g}r"
    groups: dict[tuple[str, str, int], list[dict]] = defaultdict(list)
    for r in rows:
        if r.get(key) is None:
            continue
        groups[r["protocol"], r["method"], bin_index(r[key], edges)].append(r)
    out: Binned = defaultdict(dict)
    for (protocol, method, b), group in sorted(groups.items(), key=lambda kv: kv[0][2]):
        cell = (relative_recalls(group)[recall], len(group))
        out[protocol].setdefault(method, {})[bin_label(edges, b)] = cell
    return dict(out)


def recall_by_rotation(rows: list[dict]) -> Binned:
    """``recall_by`` the angle of the pairs' true rotation (``true_rot_deg``, degrees)."""
    return recall_by(rows, "true_rot_deg", ROTATION_BINS)


def recall_by_overlap(rows: list[dict]) -> Binned:
    """``recall_by`` the pairs' ``overlap`` (what the two clouds share under the true pose)."""
    return recall_by(rows, "overlap", OVERLAP_BINS)


def check_methods(methods) -> tuple[str, ...]:
    methods = tuple(methods)
    unknown = [m for m in methods if m not in METHODS]
    if unknown or not methods:
        raise ValueError(f"--methods: unknown {unknown}; known: {', '.join(METHODS)}")
    return methods


def _gt_match(pair: EvalPair) -> np.ndarray:
    """(N,) the true tgt row of each src row, -1 where it has none."""
    gt = np.full(len(pair.src), -1)
    if len(pair.corr):
        gt[pair.corr[:, 0]] = pair.corr[:, 1]
    return gt


def _oracle(pair: EvalPair, pose: PoseConfig):
    """Ground-truth matches (at most K_c) through RANSAC: zero error on exact pairs."""
    corr = pair.corr[: pose.top_k]
    if len(corr) < 3:
        return np.eye(4), False, "fewer than 3 true matches", None
    est = ransac_with(pair.src[corr[:, 0]], pair.tgt[corr[:, 1]], pose)
    return est.transform, est.success, est.reason, None


def run_method(
    pair: EvalPair, method: str, models: dict, pose: PoseConfig, baseline: BaselineParams
):
    """-> (transform (4, 4), a pose was found, reason, matches (K, 2) or None, quality: the
    model's fitness, inlier RMSE, match inlier share and quality-judged success, else {})."""
    if method == "oracle":
        return (*_oracle(pair, pose), {})
    if method in BASELINES:
        r = classical_register(pair.src, pair.tgt, method, baseline, pose)
        return r.transform, r.success, r.reason, None, {}
    model = models["champion" if method == "champion" else "rocnet"]
    r = register(pair.src, pair.tgt, model, pose=pose, **METHOD_OPTIONS.get(method, {}))
    quality = {
        "fitness": r.fitness,
        "inlier_rmse": r.inlier_rmse,
        "match_inlier_ratio": r.match_inlier_ratio,
        "reliable": r.success,
        "network_pass": r.network_pass,
        "orientations": r.orientations,
        "pose_source": r.pose_source,
        "fallback_match_inliers": r.fallback_match_inliers,
    }
    matches = np.stack([r.src_indices, r.tgt_indices], 1)
    return r.transform, r.pose_found, r.reason, matches, quality


def evaluate_pair(
    pair: EvalPair,
    methods,
    models: dict | None = None,
    pose: PoseConfig | None = None,
    baseline: BaselineParams | None = None,
    keep_matches: bool = False,
) -> list[dict]:
    """Every method on one pair -> one row each: errors, success and reason, time, Table 5's
    matching counts where the method matches points and the truth is known."""
    pose, baseline, models = pose or PoseConfig(), baseline or BaselineParams(), models or {}
    rows = []
    maps = SelfMaps(pair.shape) if pair.shape is not None else None  # once for all methods
    overlap = true_overlap(pair)  # once per pair too (a degenerate pair fails below: None)
    for method in check_methods(methods):
        t0 = time.perf_counter()
        try:
            transform, ok, reason, matches, quality = run_method(
                pair, method, models, pose, baseline
            )
        except ValueError as e:  # degenerate input: counted as a failure, with its reason
            transform, ok, reason, matches, quality = np.eye(4), False, str(e), None, {}
        seconds = time.perf_counter() - t0
        if not ok:
            transform = np.eye(4)
        rot, trans = pair_errors(transform[None], pair.pose[None])
        row = {
            "pair": pair.id,
            "protocol": pair.protocol,
            "method": method,
            "success": bool(ok),
            "reason": reason,
            "rot_err": float(rot[0]),
            "trans_err": float(trans[0]),
            "seconds": seconds,
            "radius": object_radius(pair.src),
            "true_rot_deg": float(rotation_angle_deg(np.asarray(pair.pose)[:3, :3])),
            "overlap": overlap,
            "transform": transform.ravel().tolist(),
            "pose": np.asarray(pair.pose).ravel().tolist(),
            **quality,
        }
        if maps is not None:
            row["sym_rot_err"], row["sym_trans_err"] = symmetric_errors(transform, pair.pose, maps)
        if matches is not None and len(matches):
            row["kc_inlier_ratio"] = inlier_ratio(pair, matches)
        if matches is not None and len(pair.corr):
            gt = _gt_match(pair)
            pred = np.full(len(pair.src), -1)
            pred[matches[:, 0]] = matches[:, 1]
            row["match_correct"] = int(((pred == gt) & (pred >= 0)).sum())
            row["match_predicted"] = int((pred >= 0).sum())
            row["match_true"] = int((gt >= 0).sum())
            row["match_agree"] = int((pred == gt).sum())
            row["match_points"] = len(gt)
        if keep_matches and matches is not None:
            row["matches"] = matches.tolist()
        rows.append(row)
    return rows


def aggregate(rows: list[dict]) -> dict[str, dict[str, dict[str, float]]]:
    """Rows -> {protocol: {method: metrics}}, plus an "all" protocol when there are several.
    Metrics: the paper's RMSE / MAE, isotropic means and medians, recalls, failures, pairs,
    the median time per pair, and Table 5's precision / accuracy / recall / F1 of the matches
    used for the pose (the K_c best mutual matches)."""
    groups: dict[tuple[str, str], list[dict]] = defaultdict(list)
    for r in rows:
        groups[r["protocol"], r["method"]].append(r)
        groups["all", r["method"]].append(r)
    if len({r["protocol"] for r in rows}) == 1:
        groups = {k: v for k, v in groups.items() if k[0] != "all"}
    out: dict[str, dict[str, dict[str, float]]] = defaultdict(dict)
    order = sorted(groups, key=lambda k: (k[0] == "all", k[0]))  # methods in the run's order
    for protocol, method in order:
        group = groups[protocol, method]
        pred = np.stack([np.reshape(r["transform"], (4, 4)) for r in group])
        gt = np.stack([np.reshape(r["pose"], (4, 4)) for r in group])
        m = registration_metrics(pred, gt)
        m["failures"] = float(sum(not r["success"] for r in group))
        m["pairs"] = float(len(group))
        m["seconds_median"] = float(np.median([r["seconds"] for r in group]))
        m.update(relative_recalls(group))
        if all("sym_rot_err" in r for r in group):
            m.update(relative_recalls(group, symmetric=True))
        if all("kc_inlier_ratio" in r for r in group):
            m["kc_inlier_ratio"] = float(np.median([r["kc_inlier_ratio"] for r in group]))
        if all("match_correct" in r for r in group):
            m.update(_matching(group))
        out[protocol][method] = m
    return dict(out)


def _matching(group: list[dict]) -> dict[str, float]:
    correct = sum(r["match_correct"] for r in group)
    predicted = sum(r["match_predicted"] for r in group)
    true = sum(r["match_true"] for r in group)
    precision = correct / predicted if predicted else 0.0
    recall = correct / true if true else 0.0
    f1 = 2 * precision * recall / (precision + recall) if precision + recall else 0.0
    accuracy = sum(r["match_agree"] for r in group) / sum(r["match_points"] for r in group)
    return {
        "match_precision": precision,
        "match_recall": recall,
        "match_f1": f1,
        "match_accuracy": accuracy,
    }
