"""The embedded default dataset: CAD-like shapes generated from Open3D primitives.

A category is a fixed recipe of 2 to 5 primitives (box, cylinder, cone, torus, sphere, arrow,
capsule-like cylinders, platonic solids) with base sizes and placements; each instance jitters
sizes, placements and part orientations. A shape is deterministic from (category, seed), sampled
on its surface by area and scaled into the unit sphere as ModelNet40 objects are.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import open3d as o3d
from scipy.spatial.transform import Rotation

from rocnet.geometry import sample_surface

PRIMITIVES = ("box", "cylinder", "cone", "torus", "sphere", "arrow", "tetrahedron", "octahedron")
NUM_CATEGORIES = 24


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


def make_shape(category: int, seed: int, num_points: int = 2048) -> Shape:
    """One instance of ``category``: its recipe jittered by ``seed``, sampled on the surface."""
    if not 0 <= category < NUM_CATEGORIES:
        raise ValueError(f"category must be in [0, {NUM_CATEGORIES}), got {category}")
    rng = np.random.default_rng([category, seed])
    vertices, triangles, offset = [], [], 0
    for kind, size, centre, rotvec in category_recipe(category):
        v, f = _primitive(kind, size * rng.uniform(0.75, 1.3, size=3))
        jitter = Rotation.from_rotvec(rng.normal(scale=0.15, size=3))
        rot = (jitter * Rotation.from_rotvec(rotvec)).as_matrix()
        v = v @ rot.T + centre + rng.normal(scale=0.08, size=3)
        vertices.append(v)
        triangles.append(f + offset)
        offset += len(v)
    points = sample_surface(np.concatenate(vertices), np.concatenate(triangles), num_points, rng)
    points -= points.mean(0)
    points /= np.linalg.norm(points, axis=1).max()
    return Shape(points=points, category=category, name=f"gen{category:02d}", seed=seed)
