import numpy as np
import pytest
import torch
from scipy.spatial.transform import Rotation

from rocnet.geometry import (
    apply_transform,
    compose,
    invert_transform,
    kabsch,
    kabsch_batch,
    kabsch_triplets,
    make_transform,
    point_to_plane,
    random_pose,
    rotation_angle_deg,
    sample_surface,
)


def test_kabsch_is_exact_on_noiseless_points():
    rng = np.random.default_rng(1)
    src = rng.normal(size=(50, 3))
    pose = random_pose(rng)
    np.testing.assert_allclose(kabsch(src, apply_transform(src, pose)), pose, atol=1e-12)


def test_weighted_kabsch_ignores_zero_weight_outliers():
    rng = np.random.default_rng(2)
    src = rng.normal(size=(40, 3))
    pose = random_pose(rng)
    tgt = apply_transform(src, pose)
    tgt[:10] += rng.normal(size=(10, 3))  # corrupted matches
    w = np.r_[np.zeros(10), np.ones(30)]
    np.testing.assert_allclose(kabsch(src, tgt, w), pose, atol=1e-12)
    assert np.abs(kabsch(src, tgt) - pose).max() > 1e-2


def test_point_to_plane_converges_to_the_pose_of_exact_pairs():
    rng = np.random.default_rng(4)
    src = rng.normal(size=(60, 3))
    pose = random_pose(rng, max_angle_deg=15.0, max_translation=0.2)
    normals = rng.normal(size=(60, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    out = point_to_plane(src, apply_transform(src, pose), normals, np.eye(4), steps=6)
    np.testing.assert_allclose(out, pose, atol=1e-9)


def test_point_to_plane_lets_points_slide_along_a_plane_but_not_off_it():
    """Two samples of the plane z = 0 that do not coincide: point-to-point pairs pull the
    pose sideways by their offsets, the plane term does not; the small point term still fixes
    the slide the plane leaves free, so the result is finite and in the plane."""
    rng = np.random.default_rng(5)
    src = np.c_[rng.uniform(-1, 1, size=(200, 2)), np.zeros(200)]
    offset = np.c_[rng.normal(scale=0.03, size=(200, 2)) + [0.02, 0.0], np.zeros(200)]
    tgt = src + offset
    normals = np.tile([0.0, 0.0, 1.0], (200, 1))
    start = make_transform(Rotation.from_rotvec([0.05, -0.03, 0.0]).as_matrix(), [0, 0, 0.1])
    out = point_to_plane(src, tgt, normals, start, steps=5)
    moved = apply_transform(src, out)
    assert np.abs(moved[:, 2]).max() < 1e-6  # back on the plane
    assert np.isfinite(out).all() and rotation_angle_deg(out[:3, :3]) < 5.0


def test_point_to_plane_on_collinear_pairs_stays_finite():
    """Pairs all on one line leave the turn about it free: no crash, no NaN, and the pairs
    end on their partners' planes."""
    src = np.c_[np.linspace(-1, 1, 20), np.zeros(20), np.zeros(20)]
    tgt = src + [0.0, 0.0, 0.05]
    normals = np.tile([0.0, 0.0, 1.0], (20, 1))
    out = point_to_plane(src, tgt, normals, np.eye(4))
    assert np.isfinite(out).all()
    np.testing.assert_allclose(apply_transform(src, out)[:, 2], 0.05, atol=1e-9)


def test_kabsch_never_returns_a_reflection():
    rng = np.random.default_rng(3)
    src = rng.normal(size=(20, 3))
    mirrored = src * np.array([1, 1, -1])
    rotation = kabsch(src, mirrored)[:3, :3]
    assert np.linalg.det(rotation) == pytest.approx(1.0)


def test_triplet_kabsch_matches_svd_kabsch_under_noise():
    rng = np.random.default_rng(4)
    src = rng.normal(size=(200, 3, 3))
    tgt = apply_transform(src, random_pose(rng)) + rng.normal(scale=0.01, size=src.shape)
    fast, valid = kabsch_triplets(src, tgt)
    assert valid.all()
    np.testing.assert_allclose(fast, kabsch_batch(src, tgt), atol=1e-9)


def test_triplet_kabsch_flags_collinear_samples():
    line = np.array([[[0, 0, 0], [1, 1, 1], [2, 2, 2]]], dtype=float)
    _, valid = kabsch_triplets(line, line)
    assert not valid[0]


def test_euler_round_trip_in_dcp_convention():
    rng = np.random.default_rng(5)
    for _ in range(100):
        angles = rng.uniform(0, 45, size=3)
        matrix = Rotation.from_euler("zyx", angles, degrees=True).as_matrix()
        np.testing.assert_allclose(
            Rotation.from_matrix(matrix).as_euler("zyx", degrees=True), angles, atol=1e-9
        )


def test_random_pose_is_within_the_modelnet_protocol():
    rng = np.random.default_rng(6)
    poses = np.stack([random_pose(rng) for _ in range(2000)])
    euler = Rotation.from_matrix(poses[:, :3, :3]).as_euler("zyx", degrees=True)
    assert euler.min() >= 0 and euler.max() <= 45
    assert euler.max() > 44 and euler.min() < 1  # the whole range is used
    t = poses[:, :3, 3]
    assert np.abs(t).max() <= 0.5 and np.abs(t).max() > 0.49
    np.testing.assert_allclose(np.linalg.det(poses[:, :3, :3]), 1.0)


def test_invert_and_compose():
    rng = np.random.default_rng(7)
    a, b = random_pose(rng), random_pose(rng)
    np.testing.assert_allclose(compose(a, invert_transform(a)), np.eye(4), atol=1e-12)
    pts = rng.normal(size=(10, 3))
    np.testing.assert_allclose(
        apply_transform(pts, compose(a, b)), apply_transform(apply_transform(pts, b), a)
    )


def test_apply_transform_agrees_between_numpy_and_torch():
    rng = np.random.default_rng(8)
    pts, pose = rng.normal(size=(2, 30, 3)), np.stack([random_pose(rng), random_pose(rng)])
    out = apply_transform(torch.from_numpy(pts), torch.from_numpy(pose)).numpy()
    np.testing.assert_allclose(out, apply_transform(pts, pose), atol=1e-12)


def test_rotation_angle():
    r = make_transform(Rotation.from_euler("z", 30, degrees=True).as_matrix(), np.zeros(3))
    assert rotation_angle_deg(r[:3, :3]) == pytest.approx(30.0)


def test_surface_sampling_is_by_area_and_deterministic():
    # Two triangles of area 1/2 and 1/2 * 9: the larger gets ~90% of the samples.
    v = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [10, 0, 0], [13, 0, 0], [10, 3, 0]], float)
    f = np.array([[0, 1, 2], [3, 4, 5]])
    pts = sample_surface(v, f, 10_000, np.random.default_rng(0))
    assert abs((pts[:, 0] >= 10).mean() - 0.9) < 0.02
    np.testing.assert_array_equal(pts, sample_surface(v, f, 10_000, np.random.default_rng(0)))
