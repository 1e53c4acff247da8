"""Real inputs in register(): a voxel grid evens out a scanner's density before the subsample,
on the real bun000 / bun045 range scans at full resolution (metres, about 40k points each)."""

from pathlib import Path

import numpy as np
import pytest
from scipy.spatial import cKDTree

from datagen.pairs import make_pair
from datagen.sources import load_generated, load_scans
from rocnet import register
from rocnet.evaluation import EvalPair, inlier_ratio, relative_recalls
from rocnet.geometry import object_radius
from rocnet.registration import _subsample, even_subsample, voxel_subset

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data"
needs_shared = pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/data is absent")


def spacing_spread(points: np.ndarray) -> float:
    """Coefficient of variation of the nearest-neighbour distances: 0 for an even density."""
    d = cKDTree(points).query(points, k=2)[0][:, 1]
    return float(d.std() / d.mean())


def test_a_voxel_grid_keeps_one_point_per_cell_and_evens_the_density():
    rng = np.random.default_rng(0)
    # A plane sampled 20x denser on one half, as a scanner sees near and far surfaces.
    dense = rng.uniform([0, 0, 0], [0.5, 1, 0], size=(20000, 3))
    sparse = rng.uniform([0.5, 0, 0], [1, 1, 0], size=(1000, 3))
    points = np.concatenate([dense, sparse])
    keep = voxel_subset(points, 0.04, rng)
    cells = np.floor(points[keep] / 0.04).astype(int)
    assert len(np.unique(cells, axis=0)) == len(keep)  # one point per occupied cell
    near = (points[keep, 0] < 0.5).mean()
    assert 0.4 < near < 0.6  # even: about half the kept points on each half
    picked = even_subsample(points, 0.04, 300, rng)
    assert len(picked) == 300 and len(np.unique(picked)) == 300
    plain = _subsample(len(points), 300, rng)
    assert (points[plain, 0] < 0.5).mean() > 0.9  # a plain random subset keeps the imbalance


@needs_shared
def test_full_resolution_scans_in_metres_are_registered_with_an_even_subsample():
    scans = {s.name: s for s in load_scans(SHARED / "bunny")[0]}
    a, b = scans["bun000"], scans["bun045"]
    assert len(a.points) > 30000 and len(b.points) > 30000
    rng = np.random.default_rng(0)
    voxel = 0.02 * object_radius(a.points)
    even = a.points[even_subsample(a.points, voxel, 1024, rng)]
    plain = a.points[_subsample(len(a.points), 1024, rng)]
    assert spacing_spread(even) < 0.8 * spacing_spread(plain)
    result = register(a.points, b.points)  # the shipped model, defaults
    assert result.transform.shape == (4, 4)
    assert result.src_indices.max() < len(a.points) and result.tgt_indices.max() < len(b.points)
    assert result.timings["total"] < 30


def test_inlier_ratio_and_relative_recall_are_measured_in_object_radii():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(100, 3)) * 0.1  # a small object, in metres
    pose = np.eye(4)
    pose[:3, 3] = [0.01, 0, 0]
    tgt = src + pose[:3, 3]
    pair = EvalPair("p", "real", src, tgt, pose, np.zeros((0, 2), int))
    r = object_radius(src)
    right = np.stack([np.arange(50), np.arange(50)], 1)
    wrong = np.stack([np.arange(50), np.roll(np.arange(50), 7)], 1)
    assert inlier_ratio(pair, right, 0.05) == 1.0
    assert inlier_ratio(pair, np.concatenate([right, wrong]), 0.05) == pytest.approx(0.5, abs=0.05)
    rows = [
        {"rot_err": 0.5, "trans_err": 0.004 * r, "radius": r},
        {"rot_err": 3.0, "trans_err": 0.03 * r, "radius": r},
        {"rot_err": 3.0, "trans_err": 0.2 * r, "radius": r},
    ]
    rec = relative_recalls(rows)
    assert rec["recall_1deg_0.01r"] == pytest.approx(1 / 3)
    assert rec["recall_5deg_0.05r"] == pytest.approx(2 / 3)


def test_dense_normals_come_from_the_whole_cloud_and_still_register():
    """normals=dense: the PCA normals of the voxel-thinned whole cloud at each subsample point,
    instead of the subsample's own; on a dense sphere both point outwards, and a pair still
    registers."""
    from rocnet.pretrained import load_pretrained
    from rocnet.registration import normals_at

    model = load_pretrained()
    rng = np.random.default_rng(0)
    sphere = rng.normal(size=(20000, 3))
    sphere /= np.linalg.norm(sphere, axis=1, keepdims=True)
    sub = sphere[rng.choice(20000, 500, replace=False)]
    n = normals_at(sub, sphere, model.config)
    assert np.sum(n * sub, axis=1).min() > 0.95
    shape = load_generated(1, seed=11)[0][0]
    pair = make_pair(shape.points, "partial_noise", np.random.default_rng(11))
    result = register(pair.src, pair.tgt, model, normals="dense")
    assert result.success and result.transform.shape == (4, 4)
    with pytest.raises(ValueError, match="normals: subsample or dense"):
        register(pair.src, pair.tgt, model, normals="full")
