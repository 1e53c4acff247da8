"""Source shapes for datagen: each loader returns ``(shapes, skipped)``.

A ``SourceShape`` is a dense (P, 3) sample of one object's surface (or one real scan, with its
pose); ``skipped`` lists ``(name, reason)`` for inputs that could not be used, so a run records
them in its manifest and goes on.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from pathlib import Path

import h5py
import numpy as np
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from datagen.shapes import FAMILIES, NUM_CATEGORIES, make_shape
from rocnet.geometry import make_transform, unit_sphere
from rocnet.io import SUPPORTED, read_points

# "scans": range scans with a Stanford .conf (``load_scans``); "bunny" is its first name.
SOURCE_KINDS = ("generated", "modelnet_h5", "modelnet_resampled", "folder", "scans", "bunny")


@dataclass
class SourceShape:
    points: np.ndarray  # (P, 3) float32, surface samples (or a real scan)
    name: str  # unique within the source, e.g. "airplane_0126" or "gen03_s17"
    label: int = -1  # class index, -1 if unknown
    category: str = ""
    pose: np.ndarray | None = None  # (4, 4) scan -> common frame, for real scans
    tags: list[str] = field(default_factory=list)  # e.g. ["symmetric"]


Skipped = list[tuple[str, str]]


def fingerprint(paths: list[Path]) -> str:
    """A short hash of the source files' names, sizes and first bytes (cheap, stable)."""
    h = hashlib.sha256()
    for p in sorted(paths):
        st = p.stat()
        h.update(f"{p.name}:{st.st_size}:".encode())
        with open(p, "rb") as f:
            h.update(f.read(4096))
    return h.hexdigest()[:16]


# -- the embedded default ---------------------------------------------------------------------


def rotational_symmetry(points: np.ndarray, tol: float = 0.01) -> bool:
    """True when the cloud maps onto itself under a rotation of 90 or 180 degrees about one of
    its principal axes (nearest-neighbour distance below ``tol`` for 99% of points)."""
    centred = points - points.mean(0)
    _, vecs = np.linalg.eigh(centred.T @ centred)
    tree = cKDTree(centred)
    for axis in vecs.T:
        for angle in (np.pi / 2, np.pi):
            moved = centred @ Rotation.from_rotvec(axis * angle).as_matrix().T
            if np.quantile(tree.query(moved)[0], 0.99) < tol:
                return True
    return False


def load_generated(
    count: int, seed: int = 0, num_points: int = 4096, family: str = "primitives"
) -> tuple[list, Skipped]:
    """``count`` generated shapes of ``family``, cycling through its categories; deterministic
    from seed."""
    return generated_shapes(range(count), seed, num_points, family), []


def generated_shapes(
    indices: range, seed: int = 0, num_points: int = 4096, family: str = "primitives"
) -> list[SourceShape]:
    """Generated shapes ``indices`` of the source (``family``, ``seed``): shape i is the same
    whichever range makes it, so chunks made apart (datagen's Ray tasks) join into
    ``load_generated``'s list."""
    shapes = []
    for i in indices:
        category = i % NUM_CATEGORIES
        shape_seed = seed * 1_000_003 + i
        s = make_shape(category, shape_seed, num_points, family)
        tags = ["symmetric"] if rotational_symmetry(s.points[:1024], tol=0.02) else []
        shapes.append(
            SourceShape(
                s.points.astype(np.float32), f"{s.name}_s{shape_seed}", category, s.name, tags=tags
            )
        )
    return shapes


# -- ModelNet40 -------------------------------------------------------------------------------


def _read_lines(path: Path) -> list[str]:
    if not path.is_file():
        raise ValueError(f"{path}: file not found")
    return [ln.strip() for ln in path.read_text().splitlines() if ln.strip()]


def load_modelnet_h5(folder: str | Path, split: str = "train", num_points: int = 1024):
    """``modelnet40_ply_hdf5_2048``: ``{split}_files.txt`` lists h5 files (resolved by file name
    inside ``folder``), each with ``data`` (S, 2048, 3), ``label`` (S, 1) and optionally
    ``normal``. The first ``num_points`` points of each shape are used, as in DCP and PRNet."""
    folder = Path(folder)
    names = _read_lines(folder / "shape_names.txt")
    shapes, skipped = [], []
    for entry in _read_lines(folder / f"{split}_files.txt"):
        path = folder / Path(entry).name
        try:
            with h5py.File(path, "r") as f:
                data, labels = np.asarray(f["data"]), np.asarray(f["label"]).reshape(-1)
                ids = [i.decode() for i in f["shape_id"]] if "shape_id" in f else None
        except (OSError, KeyError) as e:
            skipped.append((path.name, f"unreadable h5 ({type(e).__name__}: {e})"))
            continue
        if data.ndim != 3 or data.shape[2] != 3 or len(labels) != len(data):
            skipped.append((path.name, f"unexpected shapes data {data.shape} label {labels.shape}"))
            continue
        for i, (pts, label) in enumerate(zip(data, labels, strict=True)):
            name = ids[i] if ids else f"{path.stem}_{i:04d}"
            if not np.isfinite(pts).all():
                skipped.append((name, "non-finite coordinates"))
                continue
            shapes.append(
                SourceShape(pts[:num_points].astype(np.float32), name, int(label), names[label])
            )
    return shapes, skipped


def load_modelnet_resampled(folder: str | Path, split: str = "train"):
    """``modelnet40_normal_resampled``: ``<class>/<id>.txt`` with x,y,z,nx,ny,nz rows, listed
    by ``modelnet40_{split}.txt``; classes from ``modelnet40_shape_names.txt``."""
    folder = Path(folder)
    names = _read_lines(folder / "modelnet40_shape_names.txt")
    index = {n: i for i, n in enumerate(names)}
    shapes, skipped = [], []
    for shape_id in _read_lines(folder / f"modelnet40_{split}.txt"):
        category = shape_id.rsplit("_", 1)[0]
        path = folder / category / f"{shape_id}.txt"
        if category not in index:
            skipped.append((shape_id, f"unknown class {category!r}"))
            continue
        try:
            pts = read_points(path)
        except ValueError as e:
            skipped.append((shape_id, str(e)))
            continue
        shapes.append(SourceShape(pts.astype(np.float32), shape_id, index[category], category))
    return shapes, skipped


def unseen_categories(shapes: list[SourceShape], split: str) -> list[SourceShape]:
    """DCP / PRNet's unseen-categories split: train on labels 0-19, test on 20-39."""
    keep = range(0, 20) if split == "train" else range(20, 40)
    return [s for s in shapes if s.label in keep]


# -- the user's own files ---------------------------------------------------------------------


def load_folder(folder: str | Path):
    """Every supported file under ``folder`` (recursively); the sub-folder is the category.

    Each cloud is centred and scaled into the unit sphere (``unit_sphere``), whatever its unit:
    the synthetic protocols' noise, translations and ground-truth radius are in those units, as
    for ModelNet40 and the generated shapes (a scan in millimetres would otherwise get noise of
    0.01 mm and no true match within 0.05 mm)."""
    folder = Path(folder)
    shapes, skipped = [], []
    files = sorted(p for p in folder.rglob("*") if p.suffix.lower() in SUPPORTED and p.is_file())
    categories = sorted({p.parent.relative_to(folder).as_posix() for p in files})
    for path in files:
        name = path.relative_to(folder).as_posix()
        try:
            pts = read_points(path, rng=np.random.default_rng(0))
        except ValueError as e:
            skipped.append((name, str(e)))
            continue
        cat = path.parent.relative_to(folder).as_posix()
        shapes.append(
            SourceShape(unit_sphere(pts).astype(np.float32), name, categories.index(cat), cat)
        )
    return shapes, skipped


# -- range scans with their alignment (the Stanford repository's .conf) -----------------------


def conf_pose(tx, ty, tz, qx, qy, qz, qw) -> np.ndarray:
    """A ``bmesh`` line's pose as the 4x4 map scan -> common frame: p_world = R^T p + t with
    R = Rotation.from_quat([qx, qy, qz, qw]) (the convention measured on bun.conf in
    ../shared/data)."""
    r = Rotation.from_quat([qx, qy, qz, qw]).as_matrix()
    return make_transform(r.T, np.array([tx, ty, tz]))


def conf_file(path: str | Path) -> Path:
    """The alignment file of a scan set: ``path`` itself when it is a file, else the one
    ``*.conf`` in the folder ``path`` (bun.conf, dragonStandRight.conf, ...)."""
    path = Path(path)
    if path.is_file():
        return path
    found = sorted(path.glob("*.conf"))
    if len(found) != 1:
        names = ", ".join(f.name for f in found)
        what = f"{len(found)} .conf files ({names})" if found else "no *.conf"
        raise ValueError(
            f"{path}: scans need one alignment file (Stanford .conf: 'bmesh NAME tx ty tz qx qy "
            f"qz qw' per scan), found {what}; name the one to use as the path"
        )
    return found[0]


def load_scans(path: str | Path):
    """Range scans of one object with their poses: the ``bmesh`` lines of a Stanford .conf
    (``conf_file``) whose scans are present beside it, each a ``SourceShape`` with ``pose``."""
    conf = conf_file(path)
    shapes, skipped = [], []
    for n, line in enumerate(_read_lines(conf), 1):
        parts = line.split()
        if parts[0] != "bmesh":
            continue
        try:
            if len(parts) != 9:
                raise ValueError(f"{len(parts) - 2} numbers, not 7")
            pose = conf_pose(*(float(v) for v in parts[2:]))
        except ValueError as e:
            raise ValueError(f"{conf}: line {n}: bad bmesh line ({e}): {line!r}") from None
        scan = conf.parent / parts[1]
        if not scan.is_file():
            skipped.append((parts[1], f"listed in {conf.name} but not present"))
            continue
        try:
            pts = read_points(scan)
        except ValueError as e:
            skipped.append((parts[1], str(e)))
            continue
        shapes.append(SourceShape(pts.astype(np.float32), Path(parts[1]).stem, 0, conf.stem, pose))
    return shapes, skipped


@dataclass(frozen=True)
class SourceConfig:
    """Where a job's shapes come from (datagen, and the evaluator's generated pairs)."""

    kind: str = "generated"  # one of SOURCE_KINDS
    path: str | None = None
    split: str = "train"  # train / test (ModelNet lists), ignored by other kinds
    unseen_categories: bool = False  # DCP / PRNet: train on labels 0-19, test on 20-39
    count: int = 240  # generated shapes
    seed: int = 0  # generated shapes
    family: str = "primitives"  # generated shapes: a family of datagen/shapes.py
    points: int = 4096  # generated shapes: surface samples each (virtual scans want 16,384)

    def __post_init__(self):
        if self.family not in FAMILIES:
            raise ValueError(
                f"source.family: unknown {self.family!r}; known: {', '.join(FAMILIES)}"
            )


def load_shapes(cfg: SourceConfig) -> tuple[list[SourceShape], Skipped]:
    """The shapes ``cfg`` names (the test or train categories when ``unseen_categories``); no
    usable shape is a ValueError naming the source."""
    shapes, skipped = load_source(
        cfg.kind,
        cfg.path,
        cfg.split,
        count=cfg.count,
        seed=cfg.seed,
        points=cfg.points,
        family=cfg.family,
    )
    if cfg.unseen_categories:
        shapes = unseen_categories(shapes, cfg.split)
    if not shapes:
        reasons = "; ".join(f"{n}: {r}" for n, r in skipped[:3])
        raise ValueError(f"source {cfg.kind} {cfg.path or ''}: no usable shapes ({reasons})")
    return shapes, skipped


def load_source(kind: str, path: str | None = None, split: str = "train", **options):
    """Dispatch on ``kind``; raises ValueError for an unknown kind or a missing path."""
    if kind not in SOURCE_KINDS:
        raise ValueError(f"--source: unknown kind {kind!r}; known: {', '.join(SOURCE_KINDS)}")
    if kind == "generated":
        return load_generated(
            options.get("count", 240),
            options.get("seed", 0),
            options.get("points", 4096),
            options.get("family", "primitives"),
        )
    if path is None or not Path(path).exists():
        raise ValueError(f"--source {kind}: path {path!r} does not exist")
    if kind == "modelnet_h5":
        return load_modelnet_h5(path, split)
    if kind == "modelnet_resampled":
        return load_modelnet_resampled(path, split)
    if kind == "folder":
        return load_folder(path)
    return load_scans(path)
