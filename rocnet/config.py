"""Configuration: frozen dataclasses with the paper's defaults, and one small YAML loader.

The loader rejects unknown keys (a typo in a config is an error, not a silent default) and
accepts ``key=value`` overrides from the command line, with dotted keys for nested sections.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import math
import types
import typing
from dataclasses import dataclass
from pathlib import Path
from typing import Any, TypeVar

import yaml

T = TypeVar("T")


@dataclass(frozen=True)
class ModelConfig:
    """The RoCNet network and its matching layer (paper, section "Method")."""

    dim: int = 96  # paper: d = 96, the DGCNN output and the attention width
    heads: int = 4  # paper: four attention heads
    layers: int = 6  # paper: L = 6 self/cross alternations
    dgcnn_k: int = 20  # DGCNN: k = 20 neighbours in feature space
    dgcnn_channels: tuple[int, ...] = (64, 64, 128, 256)  # DGCNN's EdgeConv widths
    # "dynamic": the paper's kNN in feature space at every layer; "static": the xyz kNN graph
    # in every layer (local descriptors; measured in docs/method.md).
    dgcnn_graph: str = "dynamic"
    # "xyz": the paper's first EdgeConv on [x_j - x_i, x_i]. "ppf": on rotation-invariant
    # point-pair features of the xyz kNN graph (|d| and the cosines between d and the normals,
    # in absolute value with normal_angle: unsigned), so the network is rotation-invariant.
    dgcnn_input: str = "xyz"
    # Beyond the paper. "fpfh": each point's FPFH (normals within fpfh_radii[0], features within
    # fpfh_radii[1], unit sphere; rocnet.fpfh.point_fpfh), mapped by a small MLP whose last layer
    # starts at zero and added to its DGCNN descriptor, so a model fine-tuned from an xyz
    # checkpoint starts from that checkpoint's function. "none": the paper's descriptor alone.
    local_features: str = "none"
    fpfh_radii: tuple[float, float] = (0.15, 0.3)
    normal_radius: float = 0.3  # paper: r = 30 cm on unit-sphere objects
    normal_max_nn: int = 128  # paper: K_nn = 128
    # "signed": the paper's angle between the sign-fixed normals, in [0, pi]. "unsigned": the
    # angle between the normals' lines, min(theta, pi - theta) in [0, pi/2], the same whichever
    # sign eq. (1) gives each normal (measured in docs/method.md: eq. (1) flips signs between
    # independently sampled views).
    normal_angle: str = "signed"
    # Eq. (2) feeds angle / (tau * 10000^(2i/d)). tau = 15 degrees, as GeoTransformer and the
    # authors' LoGDesc code feed the angle in units of 15 degrees.
    angle_tau: float = math.pi / 12
    attention_mode: str = "binned"  # "binned" (O(N^2) memory) or "exact" ((B, N, N, d) tensors)
    angle_bins: int = 1024  # table size over [0, pi] for the binned mode
    sinkhorn_iters: int = 100  # SuperGlue's log-domain Sinkhorn iteration count
    bin_score_init: float = 1.0  # SuperGlue: the learnable dustbin score starts at 1
    gap_alpha: float = 0.5  # paper, eq. (6): alpha = 0.5

    def __post_init__(self) -> None:
        _check(self.dim > 0 and self.dim % self.heads == 0, "dim must be a multiple of heads")
        _check(self.dim % 2 == 0, "dim must be even (sin/cos pairs of eq. 2)")
        _check(self.layers >= 1, "layers must be >= 1")
        _check(self.dgcnn_k >= 1 and len(self.dgcnn_channels) >= 1, "dgcnn_k, dgcnn_channels")
        _check(self.attention_mode in ("binned", "exact"), "attention_mode: binned or exact")
        _check(self.dgcnn_graph in ("dynamic", "static"), "dgcnn_graph: dynamic or static")
        _check(self.dgcnn_input in ("xyz", "ppf"), "dgcnn_input: xyz or ppf")
        _check(self.local_features in ("none", "fpfh"), "local_features: none or fpfh")
        _check(
            len(self.fpfh_radii) == 2 and 0 < self.fpfh_radii[0] <= self.fpfh_radii[1],
            "fpfh_radii: (normals, features), 0 < normals <= features",
        )
        _check(self.normal_angle in ("signed", "unsigned"), "normal_angle: signed or unsigned")
        _check(self.angle_bins >= 2, "angle_bins must be >= 2")
        _check(self.sinkhorn_iters >= 1, "sinkhorn_iters must be >= 1")
        _check(self.normal_radius > 0 and self.normal_max_nn >= 3, "normal_radius/normal_max_nn")


@dataclass(frozen=True)
class PoseConfig:
    """Hard assignment, RANSAC and the optional ICP (paper, section "Pose Estimation")."""

    top_k: int = 256  # paper: K_c = 256 best-scored mutual matches enter RANSAC
    ransac_iters: int = 500  # paper: at most 500 iterations (a round of hypotheses, here) ...
    # ... and more rounds, up to this many hypotheses in all, while the best inlier share so far
    # leaves an all-inlier sample less likely than ransac_confidence (rocnet.ransac). None: one
    # round, the paper's RANSAC. 5,000: 8 more of 256 low-overlap validation pairs registered,
    # no loss elsewhere, no slower per pair (docs/method.md, "RANSAC rounds").
    ransac_max_iters: int | None = 5000
    ransac_confidence: float = 0.999
    inlier_threshold: float = 0.05  # metres on unit-sphere objects; the noise is clipped at 0.05
    refine: tuple[float, ...] = (0.6, 0.4)  # final refits at these fractions of the threshold
    # Beyond the paper: then refit the RANSAC pose on every point's ``candidates`` most likely
    # partners (the assignment's best tgt rows; FPFH's nearest features for the FPFH baselines),
    # up to ``candidate_iters`` rounds at ``candidate_threshold``, then at the ``refine``
    # fractions of it (rocnet.ransac.refine_on_candidates). 0 rounds: the paper's pose.
    # Measured in docs/method.md, "Refit on candidates".
    candidates: int = 4
    candidate_iters: int = 10
    candidate_threshold: float = 0.08
    # Each refit point to plane, on the plane of both clouds' PCA normals within
    # ``icp_normal_radius`` ("symmetric", since session 20: independent samples never coincide,
    # and a Kabsch fit follows their offsets), on the target's alone ("plane"), or Kabsch
    # ("point", sessions 14 to 19). Measured in docs/method.md, "Point-to-plane refits".
    candidate_fit: str = "symmetric"
    # What RANSAC ranks its hypotheses by, and the passes their poses by: the inliers among the
    # K_c matches ("matches", the paper's), or the src points with any of their ``candidates``
    # most likely partners within ``inlier_threshold`` ("candidates": the whole assignment's
    # support, not only its mutual best; beyond the paper). Measured in docs/method.md,
    # "Hypotheses ranked by the candidates' support".
    ransac_score: str = "matches"
    estimator: str = "ransac"  # "ransac", or "svd" on all matches (paper's Table 7 ablation)
    icp: bool = False  # point-to-plane ICP refinement with Open3D (beyond the paper)
    icp_threshold: float = 0.05  # the correspondence distance (unit sphere) ...
    # ... times these, stage by stage: (1.0, 0.5, 0.25) is coarse to fine. One stage by default:
    # on noisy pairs the finer stages lost precision (docs/method.md, "ICP refinement").
    icp_schedule: tuple[float, ...] = (1.0,)
    # The target's PCA normals for ICP, within this radius (unit sphere; 128 neighbours at most).
    # Not eq. 1's 0.3, which blurs thin parts and let ICP slide off right poses (docs/method.md,
    # "ICP normals", session 16).
    icp_normal_radius: float = 0.15
    icp_iters: int = 30  # per stage, or until fitness and RMSE change by < 1e-6
    num_points: int = 1024  # clouds larger than this are subsampled (uniformly at random)
    # ... after a voxel grid of this share of src's radius evens out a scanner's density
    # (dense near the sensor, sparse far away); 0 turns it off. Both clouds use one voxel size.
    voxel_ratio: float = 0.02
    normalize: bool = True  # scale both clouds by one factor so src fits the unit sphere
    seed: int = 0  # RANSAC and subsampling are deterministic for a given seed
    precision: str = "auto"  # fp32 | bf16 | auto: the network's autocast (rocnet.precision)
    device: str = "auto"  # auto (CUDA when present) | cpu | cuda[:N]: where the network runs
    # PCA normals of the N-point subsample, as in training ("subsample"), or of the voxel-thinned
    # whole cloud at each subsample point ("dense"; measured in docs/method.md)
    normals: str = "subsample"
    # ``success`` (exit status 0) needs a RANSAC pose whose fitness (Open3D's, on the whole
    # clouds) and share of K_c matches kept as inliers reach these; 0 turns a test off.
    # Calibrated on validation pairs (docs/evaluation.md, "When a result is a success").
    min_fitness: float = 0.4
    min_match_inliers: float = 0.3
    # Beyond the paper: where the network's pose is not reliable by those tests (or there is
    # none), "fpfh" also tries FPFH + RANSAC (rocnet.fpfh) on the same subsampled clouds, refined
    # as the network's pose is, and keeps its pose where it has the higher fitness and at least
    # ``fallback_min_match_inliers`` of FPFH's own mutual feature matches fit it (as
    # ``min_match_inliers`` asks of the network's matches: on synthetic scans a wrong FPFH pose
    # often fits the clouds better than a right network pose, but few of its own matches; 0
    # turns that test off). The result says whose pose it is (``pose_source``). "none": the
    # network's pose alone, the paper's. Chosen on validation pairs in session 27 (docs/method.md,
    # "FPFH fallback").
    fallback: str = "fpfh"
    fallback_min_match_inliers: float = 0.08
    # Try src also in the other 23 orientations of a cube (the octahedral group): for scans whose
    # relative rotation may be beyond the model's training range, and only those: within it the
    # turned twins it finds lose pairs (12 of the scan suite's 270). About 24 times the network
    # and RANSAC time where it runs (docs/method.md, "Rotations").
    rotation_search: bool = False
    # ... where the best searched orientation's pose (after its network passes) replaces the pose
    # of src as given only with more than this many times its RANSAC inliers: a symmetric twin
    # fits about as well, and the search of before (the most inliers of the 24) lost more pairs
    # within 60 degrees than it gained beyond. 1.5: chosen on 192 turned validation scans, +3 of
    # 128 held out (session 22). 1: the most inliers after the passes.
    rotation_margin: float = 1.5
    # ... and runs only when the pose of src as given has a RANSAC inlier share among its K_c
    # matches below this (or no pose): a pose whose matches agree is kept without the search.
    # 0.4 (session 23): on 128 validation scans at any rotation, the lowest gate that lost no
    # pair to searching always, at 0.65 of its time. 1: always (docs/method.md, "Rotations").
    rotation_gate: float = 0.4
    # Beyond the paper: network passes. After a pass finds a pose, the network runs again on src
    # moved by it, where the two clouds nearly overlap; a pass replaces the pose when its RANSAC
    # has at least as many inliers among its own K_c matches, and the passes stop when it has
    # fewer. 1 is the paper's single pass (and what ``estimator="svd"`` always gets). Each pass
    # costs the network and pose time again. Measured in docs/method.md, "Network passes".
    passes: int = 3

    def __post_init__(self) -> None:
        _check(self.top_k >= 3, "top_k must be >= 3")
        _check(all(0 < f <= 1 for f in self.refine), "refine: fractions in (0, 1]")
        _check(self.ransac_iters >= 1, "ransac_iters must be >= 1")
        _check(self.candidates >= 1, "candidates must be >= 1")
        _check(self.candidate_iters >= 0, "candidate_iters must be >= 0")
        _check(self.candidate_threshold > 0, "candidate_threshold must be > 0")
        _check(
            self.candidate_fit in ("point", "plane", "symmetric"),
            "candidate_fit: point, plane or symmetric",
        )
        _check(
            self.ransac_score in ("matches", "candidates"), "ransac_score: matches or candidates"
        )
        _check(self.passes >= 1, "passes must be >= 1")
        _check(self.rotation_margin >= 1, "rotation_margin must be >= 1")
        _check(0 < self.rotation_gate <= 1, "rotation_gate must be in (0, 1]")
        _check(
            self.ransac_max_iters is None or self.ransac_max_iters >= self.ransac_iters,
            "ransac_max_iters must be None or >= ransac_iters",
        )
        _check(0 < self.ransac_confidence < 1, "ransac_confidence must be in (0, 1)")
        _check(self.inlier_threshold > 0, "inlier_threshold must be > 0")
        _check(self.estimator in ("ransac", "svd"), "estimator: ransac or svd")
        _check(self.num_points >= 16, "num_points must be >= 16")
        _check(self.voxel_ratio >= 0, "voxel_ratio must be >= 0")
        _check(self.icp_threshold > 0, "icp_threshold must be > 0")
        _check(self.icp_normal_radius > 0, "icp_normal_radius must be > 0")
        _check(self.icp_iters >= 1, "icp_iters must be >= 1")
        _check(
            len(self.icp_schedule) >= 1 and all(f > 0 for f in self.icp_schedule),
            "icp_schedule: one or more fractions > 0",
        )
        _check(self.precision in ("fp32", "bf16", "auto"), "precision: fp32, bf16 or auto")
        _check(self.device.split(":")[0] in ("auto", "cpu", "cuda"), "device: auto, cpu or cuda")
        _check(0 <= self.min_fitness <= 1, "min_fitness: in [0, 1]")
        _check(0 <= self.min_match_inliers <= 1, "min_match_inliers: in [0, 1]")
        _check(self.normals in ("subsample", "dense"), "normals: subsample or dense")
        _check(self.fallback in ("none", "fpfh"), "fallback: none or fpfh")
        _check(0 <= self.fallback_min_match_inliers <= 1, "fallback_min_match_inliers: in [0, 1]")


def _check(ok: bool, message: str) -> None:
    if not ok:
        raise ValueError(f"invalid config: {message}")


def config_to_dict(config: Any) -> dict[str, Any]:
    """Plain dict (lists for tuples), safe for YAML, JSON and ``torch.save(weights_only)``."""
    return json.loads(json.dumps(dataclasses.asdict(config)))


def config_hash(config: Any) -> str:
    """A short, stable hash of the resolved config."""
    text = json.dumps(config_to_dict(config), sort_keys=True)
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def from_dict(cls: type[T], data: dict[str, Any], where: str = "config") -> T:
    """Build dataclass ``cls`` from ``data``, rejecting unknown keys and coercing types."""
    if not isinstance(data, dict):
        raise ValueError(f"{where}: expected a mapping, got {type(data).__name__}")
    fields = {f.name: f for f in dataclasses.fields(cls)}
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise ValueError(f"{where}: unknown key(s) {unknown}; known: {sorted(fields)}")
    hints = typing.get_type_hints(cls)
    kwargs = {k: _coerce(hints[k], v, f"{where}.{k}") for k, v in data.items()}
    try:
        return cls(**kwargs)
    except ValueError as e:  # a value its own checks refuse: name the file (once)
        if str(e).startswith(where):
            raise
        raise ValueError(f"{where}: {e}") from None


def _coerce(tp: Any, value: Any, where: str) -> Any:
    origin = typing.get_origin(tp)
    if dataclasses.is_dataclass(tp):
        return from_dict(tp, value, where)
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise ValueError(f"{where}: expected a list, got {value!r}")
        (item,) = {a for a in typing.get_args(tp) if a is not Ellipsis}
        return tuple(_coerce(item, v, where) for v in value)
    if origin in (typing.Union, types.UnionType):
        args = [a for a in typing.get_args(tp) if a is not type(None)]
        return None if value is None else _coerce(args[0], value, where)
    if tp is float and isinstance(value, int | float) and not isinstance(value, bool):
        return float(value)
    if (
        tp in (int, str, bool)
        and not isinstance(value, tp)
        or tp is int
        and isinstance(value, bool)
    ):
        raise ValueError(f"{where}: expected {tp.__name__}, got {value!r}")
    return value


def parse_overrides(overrides: list[str]) -> dict[str, Any]:
    """``["model.dim=64", "pose.icp=true"]`` -> nested dict; values parsed as YAML scalars."""
    out: dict[str, Any] = {}
    for item in overrides:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise ValueError(f"override {item!r}: expected key=value")
        node = out
        *parents, leaf = key.split(".")
        for p in parents:
            node = node.setdefault(p, {})
        node[leaf] = yaml.safe_load(raw)
    return out


def merge(base: dict[str, Any], update: dict[str, Any]) -> dict[str, Any]:
    """Recursive dict merge: ``update`` wins."""
    out = dict(base)
    for k, v in update.items():
        out[k] = merge(out[k], v) if isinstance(v, dict) and isinstance(out.get(k), dict) else v
    return out


def load_yaml(path: str | Path) -> dict[str, Any]:
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"config file not found: {path}")
    try:
        data = yaml.safe_load(path.read_text()) or {}
    except yaml.YAMLError as e:
        raise ValueError(f"config file {path}: not valid YAML ({e})") from None
    if not isinstance(data, dict):
        raise ValueError(f"config file {path}: expected a mapping at the top level")
    return data


def load_config(
    cls: type[T], path: str | Path | None = None, overrides: list[str] | None = None
) -> T:
    """Load ``cls`` from an optional YAML file, then apply ``key=value`` overrides."""
    data = load_yaml(path) if path is not None else {}
    data = merge(data, parse_overrides(overrides or []))
    return from_dict(cls, data, where=str(path) if path else "config")
