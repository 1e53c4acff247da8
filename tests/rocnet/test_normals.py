import numpy as np
import open3d as o3d

from rocnet.geometry import apply_transform, random_pose
from rocnet.normals import estimate_normals


def sphere(n=1024, seed=0):
    p = np.random.default_rng(seed).normal(size=(n, 3))
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def ellipsoid(n=1024, seed=0):
    return sphere(n, seed) * np.array([1.0, 0.7, 0.45])


def test_sphere_normals_are_radial_and_point_outwards():
    pts = sphere()
    n = estimate_normals(pts, radius=0.3, max_nn=128)
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0, atol=1e-5)
    cos = np.sum(n * pts, axis=1)  # radial component of each normal
    # Eq. (1): on a convex surface x_i - mean(S_i) points outwards, and so does the kept n.
    assert cos.min() > 0.95


def test_plane_normals_are_perpendicular_to_the_plane():
    rng = np.random.default_rng(1)
    pts = np.c_[rng.uniform(-1, 1, size=(800, 2)), np.zeros(800)]
    n = estimate_normals(pts, radius=0.3, max_nn=128)
    assert np.abs(n[:, 2]).min() > 0.999


def test_sign_rule_of_equation_1_against_open3d_kdtree():
    """Recompute sum_j n_i.(x_i - x_j) over each point's hybrid neighbourhood, one point at a
    time with Open3D's KDTreeFlann: it is >= 0 for every returned normal."""
    pts = ellipsoid(600, seed=2)
    n = estimate_normals(pts, radius=0.3, max_nn=128)
    tree = o3d.geometry.KDTreeFlann(o3d.geometry.PointCloud(o3d.utility.Vector3dVector(pts)))
    for i in range(len(pts)):
        _, idx, _ = tree.search_hybrid_vector_3d(pts[i], 0.3, 128)
        assert np.sum((pts[i] - pts[np.asarray(idx)]) @ n[i]) >= -1e-9


def test_normals_move_with_the_cloud():
    pts = ellipsoid(seed=3)
    pose = random_pose(np.random.default_rng(3))
    moved = estimate_normals(apply_transform(pts, pose))
    np.testing.assert_allclose(moved, estimate_normals(pts) @ pose[:3, :3].T, atol=1e-4)


def test_isolated_points_get_finite_normals():
    pts = np.r_[sphere(200), [[5.0, 5.0, 5.0]]]
    assert np.isfinite(estimate_normals(pts)).all()


def test_normals_equal_a_brute_force_pca_of_the_radius_neighbourhoods():
    from rocnet.normals import neighbourhoods

    pts = ellipsoid(600, seed=3)
    idx, counts = neighbourhoods(pts, 0.3, 128)
    assert idx.shape[1] == counts.max() <= 128  # no all-padding columns
    got = estimate_normals(pts, radius=0.3, max_nn=128)
    d = np.linalg.norm(pts[:, None] - pts[None], axis=-1)
    for i in range(0, 600, 37):
        nbrs = pts[np.argsort(d[i])[: min(128, int((d[i] <= 0.3).sum()))]]
        n = np.linalg.eigh(np.cov(nbrs.T, bias=True))[1][:, 0]
        n = n if np.sum(n @ (pts[i] - nbrs).T) >= 0 else -n  # eq. (1)
        np.testing.assert_allclose(got[i], n, atol=1e-4)
