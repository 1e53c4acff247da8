"""Reading point clouds from files, and validating clouds at the API boundary.

Every problem becomes a ``ValueError`` that names the file or argument, raised before any tensor
or Open3D work, so a bad input never crashes deep inside a library.
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import open3d as o3d

from rocnet.geometry import sample_surface

POINT_FORMATS = (".ply", ".pcd", ".xyz")  # read by Open3D
ARRAY_FORMATS = (".npy", ".txt")
MESH_FORMATS = (".off",)
SUPPORTED = POINT_FORMATS + ARRAY_FORMATS + MESH_FORMATS
MESH_SAMPLES = 10_000  # points sampled on a mesh's surface
MAX_COORDINATE = 1e15  # beyond this, float64 distances lose every digit a pose needs
MAX_POINTS_ENV = "ROCNET_MAX_POINTS"  # the input budget: clouds larger than this are refused
DEFAULT_MAX_POINTS = 20_000_000  # 480 MB as float64 (N, 3); register() subsamples anyway
BYTES_PER_POINT = 64  # a file larger than budget x this cannot be a cloud within the budget


def max_points() -> int:
    raw = os.environ.get(MAX_POINTS_ENV)
    if raw is None:
        return DEFAULT_MAX_POINTS
    try:
        return max(1, int(raw))
    except ValueError:
        raise ValueError(f"{MAX_POINTS_ENV}={raw!r}: expected a whole number of points") from None


class JobError(RuntimeError):
    """A pipeline stage failed in a way its user can act on; the message says what was kept
    and what to do. The CLI prints it as one line and exits with status 1."""


@contextlib.contextmanager
def atomic_write(path: str | Path) -> Iterator:
    """Open a temporary file beside ``path`` for binary writing; on success it is fsynced and
    renamed onto ``path`` (readers never see a partial file), on error it is removed and
    ``path`` keeps its last good content."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            yield f
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def as_array(points):
    """An Open3D point cloud or a torch tensor -> its points as numpy; anything else as is.
    Duck-typed, so that neither library is imported here."""
    kind = type(points).__module__ or ""
    if kind.startswith("torch"):
        return points.detach().cpu().numpy()
    if kind.startswith("open3d"):
        cloud = getattr(points, "point", None)  # open3d.t.geometry.PointCloud
        if cloud is not None and not hasattr(points, "points"):
            return cloud.positions.numpy() if "positions" in cloud else np.zeros((0, 3))
        return np.asarray(points.points)  # open3d.geometry.PointCloud
    return points


def validate_cloud(points, name: str = "points", min_points: int = 3) -> np.ndarray:
    """Check an (N, 3) cloud and return it as float64. ``name`` appears in every error.

    Takes what users hold: numpy arrays of any real dtype, nested lists, torch tensors (any
    device, with or without grad) and Open3D point clouds (legacy and tensor API)."""
    try:
        raw = np.asarray(as_array(points))
        if raw.dtype.kind == "c":
            raise ValueError("complex coordinates; expected real numbers")
        arr = raw.astype(np.float64)
    except (TypeError, ValueError) as e:
        raise ValueError(f"{name}: not a numeric array ({e})") from None
    if arr.ndim != 2 or arr.shape[1] != 3:
        raise ValueError(f"{name}: expected shape (N, 3), got {arr.shape}")
    if len(arr) < min_points:
        raise ValueError(f"{name}: {len(arr)} points, at least {min_points} are needed")
    if len(arr) > max_points():
        raise ValueError(
            f"{name}: {len(arr):,} points exceed the input budget of "
            f"{max_points():,} ({MAX_POINTS_ENV})"
        )
    bad = ~np.isfinite(arr).all(axis=1)
    if bad.any():
        raise ValueError(f"{name}: {int(bad.sum())} point(s) with NaN or inf coordinates")
    if np.abs(arr).max() > MAX_COORDINATE:
        raise ValueError(f"{name}: coordinates beyond +-{MAX_COORDINATE:g}; rescale the cloud")
    if np.ptp(arr, axis=0).max() <= 1e-12 * max(1.0, np.abs(arr).max()):
        raise ValueError(f"{name}: all {len(arr)} points are identical")
    return arr


def read_points(path: str | Path, rng: np.random.Generator | None = None) -> np.ndarray:
    """Read a cloud from .ply, .pcd, .xyz, .npy, .txt or .off (a mesh is sampled on its
    surface) -> (N, 3) float64. Raises ValueError naming the file on any problem."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in SUPPORTED:
        raise ValueError(f"{path}: unknown file type {suffix!r}; supported: {', '.join(SUPPORTED)}")
    if not path.is_file():
        raise ValueError(f"{path}: file not found")
    size = path.stat().st_size
    if size == 0:
        raise ValueError(f"{path}: file is empty")
    if size > max_points() * BYTES_PER_POINT:
        raise ValueError(
            f"{path}: {size:,} bytes, more than a cloud within the input budget of "
            f"{max_points():,} points ({MAX_POINTS_ENV}) can take"
        )
    if suffix in POINT_FORMATS:
        points = _read_open3d(path)
    elif suffix == ".npy":
        points = _read_npy(path)
    elif suffix == ".txt":
        points = _read_txt(path)
    else:
        points = _read_off(path, rng or np.random.default_rng(0))
    return validate_cloud(points, name=str(path))


def _read_open3d(path: Path) -> np.ndarray:
    _check_header(path)
    with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
        cloud = o3d.io.read_point_cloud(str(path), format="auto")
    points = np.asarray(cloud.points)
    if len(points) == 0:
        raise ValueError(f"{path}: no points could be read (corrupt or truncated file?)")
    return points


def _check_header(path: Path) -> None:
    """Catch files that Open3D would half-read: a truncated PLY, or a header-less binary."""
    raw = path.read_bytes()
    head = raw[:4096]
    suffix = path.suffix.lower()
    if suffix == ".ply":
        if not head.startswith(b"ply"):
            raise ValueError(f"{path}: not a PLY file (no 'ply' magic)")
        if b"end_header" not in head:
            raise ValueError(f"{path}: PLY header is incomplete (no end_header)")
        end = head.index(b"end_header")
        _check_ply_body(
            path, head[:end].decode("ascii", "replace"), raw[end + len(b"end_header") :]
        )
    elif suffix == ".pcd" and b"DATA" not in head:
        raise ValueError(f"{path}: PCD header is incomplete (no DATA line)")
    elif suffix == ".xyz" and b"\x00" in head:
        raise ValueError(f"{path}: .xyz must be text, found binary bytes")


_PLY_SIZES = {
    "char": 1,
    "uchar": 1,
    "int8": 1,
    "uint8": 1,
    "short": 2,
    "ushort": 2,
    "int16": 2,
    "uint16": 2,
    "int": 4,
    "uint": 4,
    "int32": 4,
    "uint32": 4,
    "float": 4,
    "float32": 4,
    "double": 8,
    "float64": 8,
}


def _check_ply_body(path: Path, header: str, body: bytes) -> None:
    """When the vertex element comes first, the body must hold every declared vertex (Open3D
    would otherwise return the part it read, and print to stderr)."""
    lines = [ln.split() for ln in header.splitlines()]
    fmt = next((ln[1] for ln in lines if ln[:1] == ["format"]), None)
    if fmt is None:
        raise ValueError(f"{path}: PLY header has no format line")
    elements = [ln for ln in lines if ln[:1] == ["element"]]
    if not elements or elements[0][1] != "vertex":
        return
    count = int(elements[0][2]) if elements[0][2].isdigit() else -1
    if count <= 0:
        raise ValueError(f"{path}: PLY declares no vertices")
    if fmt == "ascii":
        rows = sum(1 for line in body.splitlines() if line.strip())
        if rows < count:
            raise ValueError(f"{path}: truncated PLY ({count} vertices declared, {rows} rows)")
        return
    props, in_vertex = [], False
    for ln in lines:
        if ln[:1] == ["element"]:
            in_vertex = ln[1] == "vertex"
        elif in_vertex and ln[:1] == ["property"]:
            if ln[1] == "list":
                return  # variable-size vertices: leave it to the reader
            props.append(_PLY_SIZES.get(ln[1], 0))
    if len(body) - 1 < count * sum(props):  # the body starts after "end_header\n"
        raise ValueError(
            f"{path}: truncated PLY ({count} vertices declared, {len(body) - 1} bytes of data)"
        )


def _read_npy(path: Path) -> np.ndarray:
    try:
        arr = np.load(path, allow_pickle=False)
    except ValueError as e:
        raise ValueError(f"{path}: not a plain .npy array ({e})") from None
    except (OSError, EOFError) as e:
        raise ValueError(f"{path}: unreadable .npy file ({e})") from None
    if arr.ndim != 2 or arr.shape[1] < 3:
        raise ValueError(f"{path}: expected an (N, 3+) array, got shape {arr.shape}")
    return arr[:, :3]


def _read_txt(path: Path) -> np.ndarray:
    """Rows of 3 or more numbers separated by commas or whitespace (x, y, z first)."""
    try:
        text = path.read_text().replace(",", " ")
        arr = np.loadtxt(text.splitlines(), ndmin=2)
    except (UnicodeDecodeError, ValueError) as e:
        raise ValueError(f"{path}: not a text table of numbers ({e})") from None
    if arr.shape[1] < 3:
        raise ValueError(f"{path}: expected at least 3 columns, got {arr.shape[1]}")
    return arr[:, :3]


def _read_off(path: Path, rng: np.random.Generator, samples: int = MESH_SAMPLES) -> np.ndarray:
    """OFF mesh, also the ModelNet variant whose first line is 'OFF<V> <F> <E>'."""
    try:
        tokens = path.read_text().split()
    except UnicodeDecodeError:
        raise ValueError(f"{path}: OFF files must be text") from None
    if not tokens or not tokens[0].startswith("OFF"):
        raise ValueError(f"{path}: not an OFF file (no 'OFF' header)")
    if tokens[0] != "OFF":  # 'OFF490' glued to the vertex count
        tokens = ["OFF", tokens[0][3:], *tokens[1:]]
    try:
        nv, nf = int(tokens[1]), int(tokens[2])
        vals = tokens[4:]
        vertices = np.array(vals[: 3 * nv], dtype=np.float64).reshape(nv, 3)
        faces, pos = [], 3 * nv
        for _ in range(nf):
            k = int(vals[pos])
            idx = [int(v) for v in vals[pos + 1 : pos + 1 + k]]
            faces.extend([idx[0], idx[i], idx[i + 1]] for i in range(1, k - 1))
            pos += 1 + k
    except (IndexError, ValueError):
        raise ValueError(f"{path}: truncated or malformed OFF file") from None
    if nf == 0:
        return vertices
    triangles = np.asarray(faces, dtype=np.int64)
    if triangles.min() < 0 or triangles.max() >= nv:
        raise ValueError(f"{path}: OFF face refers to a vertex that does not exist")
    try:
        return sample_surface(vertices, triangles, samples, rng)
    except ValueError as e:
        raise ValueError(f"{path}: {e}") from None


def write_points(
    path: str | Path,
    points: np.ndarray,
    like: str | Path | None = None,
    transform: np.ndarray | None = None,
) -> None:
    """Write a cloud to .ply / .pcd / .xyz (Open3D) or .npy, atomically.

    With ``like`` (the file the points came from, a .ply or .pcd with the same points) and
    ``transform`` (4, 4), that file's colours and normals are kept, the normals rotated with the
    points, which ``transform`` moves (``points`` is then ignored)."""
    path = Path(path)
    suffix = path.suffix.lower()
    tmp = path.with_name(f".{path.stem}.tmp{suffix}")
    source = None
    if like is not None and Path(like).suffix.lower() in (".ply", ".pcd") and suffix != ".npy":
        with o3d.utility.VerbosityContextManager(o3d.utility.VerbosityLevel.Error):
            source = o3d.io.read_point_cloud(str(like))
        if len(source.points) != len(points):  # not the same cloud: plain points
            source = None
    if source is not None:
        source.transform(np.asarray(transform, np.float64))  # points and normals
        if not o3d.io.write_point_cloud(str(tmp), source):
            raise ValueError(f"{path}: could not be written")
    elif suffix == ".npy":
        with open(tmp, "wb") as f:
            np.save(f, np.asarray(points, dtype=np.float64))
    elif suffix in POINT_FORMATS:
        cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(np.asarray(points, np.float64)))
        if not o3d.io.write_point_cloud(str(tmp), cloud):
            raise ValueError(f"{path}: could not be written")
    else:
        raise ValueError(f"{path}: cannot write {suffix!r}; use .ply, .pcd, .xyz or .npy")
    os.replace(tmp, path)
