"""The embedded default dataset: shapes generated from a recipe per category, in five families.

- ``primitives`` (the default): CAD-like shapes. A category is a fixed recipe of 2 to 5 Open3D
  primitives (box, cylinder, cone, torus, sphere, arrow, platonic solids) with base sizes and
  placements; each instance jitters sizes, placements and part orientations.
- ``organic``: detailed, asymmetric shapes, nearer to real scanned objects (statues, animals,
  stones) than primitives are. A category is an ellipsoid with 3 to 7 lobes (ears, limbs,
  heads); each instance jitters them and adds its own bumps at three scales.
- ``sculpted``: organic bodies with what they lack: flat faces beside the curved ones (1 to 3
  plane cuts, as a statue's base), thin parts (1 to 3 rods, as limbs, tails and staffs) and a
  hole (a handle, in half the categories).
- ``detailed``: the organic shapes (the same bodies, category for category and seed for seed)
  with the fine relief of real surfaces, which the other families lack: folds (sharp ridges and
  creases, 10 to 20 cycles around) and ripples at 24 and 48 cycles (each fold and ripple 0.008
  to 0.03 radii high), on a finer icosphere.
- ``composite``: shapes made of parts, as animals and statues are (a body, a head, limbs, ears):
  an organic body with 2 to 5 smaller organic blobs (a quarter to a half of its size) sunk
  into its surface, the union's surface only. Unlike the other organic families they are not
  star-shaped: parts hide one another from a camera, and they meet in concave creases.

A shape is deterministic from (family, category, seed), sampled on its surface by area and
scaled into the unit sphere as ModelNet40 objects are.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy.spatial.transform import Rotation

from rocnet.geometry import sample_surface, unit_sphere

PRIMITIVES = ("box", "cylinder", "cone", "torus", "sphere", "arrow", "tetrahedron", "octahedron")
NUM_CATEGORIES = 24  # per family
# family -> its shapes' name prefix
FAMILIES = {
    "primitives": "gen",
    "organic": "org",
    "sculpted": "scu",
    "detailed": "det",
    "composite": "cmp",
}


@dataclass(frozen=True)
class Shape:
    points: np.ndarray  # (P, 3) surface samples inside the unit sphere
    category: int
    name: str  # e.g. "gen07"
    seed: int


def _primitive(kind: str, size: np.ndarray):
    g = o3d.geometry.TriangleMesh
    if kind == "box":
        mesh = g.create_box(*size)
        mesh.translate(-size / 2)
    elif kind == "cylinder":
        mesh = g.create_cylinder(radius=size[0] / 2, height=size[2], resolution=24)
    elif kind == "cone":
        mesh = g.create_cone(radius=size[0] / 2, height=size[2], resolution=24)
    elif kind == "torus":
        mesh = g.create_torus(torus_radius=size[0] / 2, tube_radius=size[1] / 6)
    elif kind == "sphere":
        mesh = g.create_sphere(radius=size[0] / 2, resolution=12)
    elif kind == "arrow":
        mesh = g.create_arrow(
            cylinder_radius=size[0] / 8,
            cone_radius=size[0] / 4,
            cylinder_height=size[2] * 0.7,
            cone_height=size[2] * 0.3,
        )
    elif kind == "tetrahedron":
        mesh = g.create_tetrahedron(radius=size[0] / 2)
    else:
        mesh = g.create_octahedron(radius=size[0] / 2)
    return np.asarray(mesh.vertices), np.asarray(mesh.triangles)


def category_recipe(category: int) -> list[tuple[str, np.ndarray, np.ndarray, np.ndarray]]:
    """The category's parts: (primitive, base size (3,), centre (3,), rotvec (3,))."""
    rng = np.random.default_rng(10_007 + category)
    parts = []
    for p in range(int(rng.integers(2, 6))):
        kind = PRIMITIVES[int(rng.integers(len(PRIMITIVES)))]
        size = rng.uniform(0.15, 0.9, size=3)
        centre = np.zeros(3) if p == 0 else rng.uniform(-0.5, 0.5, size=3)
        rotvec = Rotation.random(random_state=int(rng.integers(2**31))).as_rotvec()
        parts.append((kind, size, centre, rotvec))
    return parts


def make_shape(
    category: int, seed: int, num_points: int = 2048, family: str = "primitives"
) -> Shape:
    """One instance of ``family``'s ``category``: its recipe jittered by ``seed``, sampled on
    the surface."""
    if not 0 <= category < NUM_CATEGORIES:
        raise ValueError(f"category must be in [0, {NUM_CATEGORIES}), got {category}")
    if family not in FAMILIES:
        raise ValueError(f"family: unknown {family!r}; known: {', '.join(FAMILIES)}")
    if family == "organic":
        return _organic_shape(category, seed, num_points)
    if family == "sculpted":
        return _sculpted_shape(category, seed, num_points)
    if family == "detailed":
        return _detailed_shape(category, seed, num_points)
    if family == "composite":
        return _composite_shape(category, seed, num_points)
    rng = np.random.default_rng([category, seed])
    parts = []
    for kind, size, centre, rotvec in category_recipe(category):
        v, f = _primitive(kind, size * rng.uniform(0.75, 1.3, size=3))
        jitter = Rotation.from_rotvec(rng.normal(scale=0.15, size=3))
        rot = (jitter * Rotation.from_rotvec(rotvec)).as_matrix()
        parts.append((v @ rot.T + centre + rng.normal(scale=0.08, size=3), f))
    points = sample_surface(*_merged(parts), num_points, rng)
    return Shape(
        unit_sphere(points),
        category=category,
        name=f"{FAMILIES['primitives']}{category:02d}",
        seed=seed,
    )


def _merged(parts: list[tuple[np.ndarray, np.ndarray]]) -> tuple[np.ndarray, np.ndarray]:
    """One mesh of several, each (vertices (V_i, 3), triangles (F_i, 3)): the vertices stacked,
    each part's triangles offset by the vertices before it."""
    offsets = np.cumsum([0] + [len(v) for v, _ in parts[:-1]])
    vertices = np.concatenate([v for v, _ in parts])
    return vertices, np.concatenate([f + o for (_, f), o in zip(parts, offsets, strict=True)])


def _jittered(d: np.ndarray, scale: float, rng: np.random.Generator) -> np.ndarray:
    """The unit direction d (3,) moved by Gaussian noise of ``scale``, unit again."""
    d = d + rng.normal(scale=scale, size=3)
    return d / np.linalg.norm(d)


def organic_recipe(
    category: int, base: int = 20_011
) -> tuple[np.ndarray, list[tuple[np.ndarray, float, float]]]:
    """The category's body: ellipsoid semi-axes (3,) and its lobes, each (unit direction (3,),
    height, width); a lobe raises the surface by height * exp((cos(angle to it) - 1) / width).
    ``base`` seeds the family's recipes."""
    rng = np.random.default_rng(base + category)
    axes = rng.uniform(0.5, 1.0, size=3)
    lobes = []
    for _ in range(int(rng.integers(3, 8))):
        d = rng.normal(size=3)
        lobes.append((d / np.linalg.norm(d), rng.uniform(0.3, 1.0), rng.uniform(0.02, 0.2)))
    return axes, lobes


@functools.cache
def _icosphere(subdivisions: int = 5) -> tuple[np.ndarray, np.ndarray]:
    """The unit icosphere, made once per level: vertices (10 * 4^s + 2, 3) and triangles
    (20 * 4^s, 3); (10,242, 3) and (20,480, 3) at the default 5."""
    mesh = o3d.geometry.TriangleMesh.create_icosahedron(1.0).subdivide_midpoint(subdivisions)
    v = np.asarray(mesh.vertices)
    return v / np.linalg.norm(v, axis=1, keepdims=True), np.asarray(mesh.triangles)


def _organic_radius(
    u: np.ndarray, recipe: tuple[np.ndarray, list], rng: np.random.Generator
) -> np.ndarray:
    """The radius r(u) (V,) of a star-shaped surface r(u) u over directions u (V, 3): the
    recipe's lobes, jittered, with bumps at three scales of the instance's own (sums of six plane
    waves each, 3 to 12 cycles around, heights 0.08 to 0.025), kept above 0.3 so the surface
    never crosses itself."""
    r = np.ones(len(u))
    for d, height, width in recipe[1]:
        d = _jittered(d, 0.15, rng)
        r += (
            height * rng.uniform(0.75, 1.3) * np.exp((u @ d - 1) / (width * rng.uniform(0.75, 1.3)))
        )
    for cycles, height in ((3.0, 0.08), (6.0, 0.05), (12.0, 0.025)):
        waves = rng.normal(size=(6, 3))
        phase = rng.uniform(0, 2 * np.pi, size=6)
        r += height * np.sin(cycles * (u @ waves.T) + phase).sum(1) / np.sqrt(6)
    return np.maximum(r, 0.3)


def _organic_shape(category: int, seed: int, num_points: int) -> Shape:
    """The category's ellipsoid and lobes with the instance's bumps (``_organic_radius``),
    stretched by the ellipsoid's axes, jittered."""
    rng = np.random.default_rng([category, seed, 1])
    u, triangles = _icosphere()
    recipe = organic_recipe(category)
    vertices = u * _organic_radius(u, recipe, rng)[:, None] * recipe[0]
    vertices = vertices * rng.uniform(0.85, 1.15, size=3)
    points = sample_surface(vertices, triangles, num_points, rng)
    return Shape(
        unit_sphere(points),
        category=category,
        name=f"{FAMILIES['organic']}{category:02d}",
        seed=seed,
    )


def _relief(u: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Fine relief (V,) over directions u (V, 3): folds, each 1 - |sin| of a plane wave (a sharp
    crease every half cycle, 10 to 20 cycles around, 0.03 radii high at most), under ripples at
    24 and 48 cycles (sums of six plane waves, 0.015 and 0.008 radii high)."""
    relief = np.zeros(len(u))
    for _ in range(3):
        w = rng.normal(size=3)
        w *= rng.uniform(10, 20) / np.linalg.norm(w)
        relief += 0.03 * rng.uniform(0.5, 1.0) * (1 - np.abs(np.sin(u @ w + rng.uniform(0, np.pi))))
    for cycles, height in ((24.0, 0.015), (48.0, 0.008)):
        waves = rng.normal(size=(6, 3))
        waves /= np.linalg.norm(waves, axis=1, keepdims=True)
        phase = rng.uniform(0, 2 * np.pi, size=6)
        relief += height * np.sin(cycles * (u @ waves.T) + phase).sum(1) / np.sqrt(6)
    return relief


def _detailed_shape(category: int, seed: int, num_points: int) -> Shape:
    """``_organic_shape``'s shape of the same category and seed (the same body, bumps and
    stretch) with fine relief (``_relief``, its own draws) on the 40,962-vertex icosphere (8
    vertices or more to a cycle of the finest ripples): the organic shape with and without relief
    side by side."""
    rng = np.random.default_rng([category, seed, 1])
    u, triangles = _icosphere(6)
    recipe = organic_recipe(category)
    r = _organic_radius(u, recipe, rng)
    stretch = recipe[0] * rng.uniform(0.85, 1.15, size=3)
    r = np.maximum(r + _relief(u, np.random.default_rng([category, seed, 3])), 0.3)
    points = sample_surface(u * r[:, None] * stretch, triangles, num_points, rng)
    return Shape(
        unit_sphere(points),
        category=category,
        name=f"{FAMILIES['detailed']}{category:02d}",
        seed=seed,
    )


@dataclass(frozen=True)
class Blob:
    """A star-shaped part: the points c + stretch * r(u) u over unit directions u, where r is
    ``_organic_radius`` of ``recipe`` drawn from ``seed`` (the same r on every call)."""

    centre: np.ndarray  # (3,)
    stretch: np.ndarray  # (3,)
    recipe: tuple[np.ndarray, list]
    seed: tuple[int, ...]

    def radius(self, u: np.ndarray) -> np.ndarray:
        """r(u) (V,) over unit directions u (V, 3)."""
        return _organic_radius(u, self.recipe, np.random.default_rng(self.seed))

    def mesh(self) -> tuple[np.ndarray, np.ndarray]:
        u, triangles = _icosphere()
        return self.centre + u * self.radius(u)[:, None] * self.stretch, triangles

    def inside(self, points: np.ndarray, margin: float = 0.002) -> np.ndarray:
        """(P,) bool: whether each point (P, 3) lies inside the blob by more than ``margin`` of
        its radius there."""
        q = (points - self.centre) / self.stretch
        length = np.linalg.norm(q, axis=1)
        u = q / np.maximum(length, 1e-12)[:, None]
        return length < (1 - margin) * self.radius(u)


def composite_blobs(category: int, seed: int) -> list[Blob]:
    """The body (first) and parts of ``composite``'s ``category``, instance ``seed``. The
    category fixes the body's recipe and, per part, a direction, a size (0.25 to 0.55 of the
    body's), how deep it is sunk (its centre 0.3 to 0.7 of its own radius out from the body's
    surface) and its own recipe; the instance jitters each and draws each blob's bumps."""
    rng = np.random.default_rng(40_013 + category)
    layout = [
        (_jittered(np.zeros(3), 1.0, rng), rng.uniform(0.25, 0.55), rng.uniform(0.3, 0.7))
        for _ in range(int(rng.integers(2, 6)))
    ]
    jitter = np.random.default_rng([category, seed, 4])
    body_recipe = organic_recipe(category, base=40_011)
    body = Blob(
        np.zeros(3),
        body_recipe[0] * jitter.uniform(0.85, 1.15, size=3),
        body_recipe,
        (category, seed, 5, 0),
    )
    blobs = [body]
    for j, (d, size, out) in enumerate(layout):
        d = _jittered(d, 0.15, jitter)
        recipe = organic_recipe(j, base=40_111 + 10 * category)
        stretch = size * jitter.uniform(0.85, 1.15) * recipe[0]
        foot = body.stretch * body.radius(d[None])[0] * d  # the body's surface along d
        centre = foot + out * jitter.uniform(0.85, 1.15) * np.linalg.norm(stretch) / np.sqrt(3) * d
        blobs.append(Blob(centre, stretch, recipe, (category, seed, 5, j + 1)))
    return blobs


def composite_surface(blobs: list[Blob], n: int, rng: np.random.Generator) -> np.ndarray:
    """n points (n, 3) uniformly by area on the surface of the union of ``blobs``: each blob's
    surface sampled by area, less what lies inside another blob, then n of what is left."""
    points = sample_surface(*_merged([b.mesh() for b in blobs]), 3 * n, rng)
    kept = np.ones(len(points), bool)
    for b in blobs:  # a blob's own surface is not inside it (by the margin)
        kept &= ~b.inside(points)
    points = points[kept]
    return points[rng.choice(len(points), n, replace=len(points) < n)]


def _composite_shape(category: int, seed: int, num_points: int) -> Shape:
    """The union of ``composite_blobs`` (``composite_surface``)."""
    rng = np.random.default_rng([category, seed, 6])
    points = composite_surface(composite_blobs(category, seed), num_points, rng)
    return Shape(
        unit_sphere(points),
        category=category,
        name=f"{FAMILIES['composite']}{category:02d}",
        seed=seed,
    )


def sculpted_recipe(category: int) -> dict:
    """The category's organic body (``organic_recipe``, its own seeds) and what is added to it:
    ``cuts``, each (unit normal (3,), depth as a share of the body's radius along it or of its
    median radius, the less), flat faces where the body is cut by a plane; ``rods``, each (unit
    direction (3,), length, radius), thin cylinders out of the surface; ``handle``: (unit
    direction (3,), ring radius, tube radius), a torus half sunk in the surface, or None."""
    rng = np.random.default_rng(30_013 + category)

    def unit():
        d = rng.normal(size=3)
        return d / np.linalg.norm(d)

    cuts = [(unit(), rng.uniform(0.4, 0.75)) for _ in range(int(rng.integers(1, 4)))]
    rods = [
        (unit(), rng.uniform(0.5, 1.0), rng.uniform(0.05, 0.1))
        for _ in range(int(rng.integers(1, 4)))
    ]
    handle = (unit(), rng.uniform(0.3, 0.5), rng.uniform(0.07, 0.12)) if category % 2 else None
    return {
        "body": organic_recipe(category, base=30_011),
        "cuts": cuts,
        "rods": rods,
        "handle": handle,
    }


def _sculpted_shape(category: int, seed: int, num_points: int) -> Shape:
    """The category's body made as ``_organic_shape`` makes one, cut flat by its planes (r(u) <=
    h / (u . n) for the plane at distance h along n keeps the surface star-shaped), with its rods
    and handle, each jittered, rooted on the cut surface."""
    rng = np.random.default_rng([category, seed, 2])
    recipe = sculpted_recipe(category)
    u, triangles = _icosphere()
    axes = recipe["body"][0] * rng.uniform(0.85, 1.15, size=3)
    r = _organic_radius(u, recipe["body"], rng)
    for n, depth in recipe["cuts"]:
        n = _jittered(n, 0.1, rng)
        plane = depth * rng.uniform(0.9, 1.1) * min(np.median(r), r[np.argmax(u @ n)])
        facing = u @ n > 1e-6
        r[facing] = np.minimum(r[facing], plane / (u[facing] @ n))
    body = u * r[:, None] * axes

    def rooted(mesh, d):
        """``mesh`` (its axis z) turned to point along d, from the body's surface there."""
        z = np.array([0.0, 0.0, 1.0])
        turn = Rotation.align_vectors(d[None], z[None])[0].as_matrix()
        root = body[np.argmax(u @ d)]
        return np.asarray(mesh.vertices) @ turn.T + root, np.asarray(mesh.triangles)

    g = o3d.geometry.TriangleMesh
    parts = [(body, triangles)]
    for d, length, radius in recipe["rods"]:
        d = _jittered(d, 0.15, rng)
        length *= rng.uniform(0.8, 1.25)
        rod = g.create_cylinder(radius=radius * rng.uniform(0.8, 1.25), height=length)
        rod.translate([0.0, 0.0, length / 2 - 0.05])  # from just under the surface outwards
        parts.append(rooted(rod, d))
    if recipe["handle"] is not None:
        d, ring, tube = recipe["handle"]
        d = _jittered(d, 0.15, rng)
        torus = g.create_torus(torus_radius=ring * rng.uniform(0.85, 1.15), tube_radius=tube)
        torus.rotate(Rotation.from_rotvec([np.pi / 2, 0, 0]).as_matrix(), center=np.zeros(3))
        parts.append(rooted(torus, d))
    points = sample_surface(*_merged(parts), num_points, rng)
    return Shape(
        unit_sphere(points),
        category=category,
        name=f"{FAMILIES['sculpted']}{category:02d}",
        seed=seed,
    )
