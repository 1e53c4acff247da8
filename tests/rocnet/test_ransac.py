import numpy as np
import pytest

from rocnet.geometry import apply_transform, random_pose
from rocnet.ransac import ransac_pose, svd_pose


def correspondences(seed=0, k=256, outliers=0.5, noise=0.0):
    rng = np.random.default_rng(seed)
    pose = random_pose(rng)
    src = rng.uniform(-1, 1, size=(k, 3))
    tgt = apply_transform(src, pose) + rng.normal(scale=noise, size=(k, 3))
    bad = rng.permutation(k)[: int(outliers * k)]
    tgt[bad] = rng.uniform(-1, 1, size=(len(bad), 3))
    return src, tgt, pose, bad


def test_ransac_recovers_the_pose_through_half_outliers_and_svd_does_not():
    src, tgt, pose, bad = correspondences()
    est = ransac_pose(src, tgt, iters=500, threshold=0.05, seed=0)
    assert est.success
    np.testing.assert_allclose(est.transform, pose, atol=1e-4)
    inlier_truth = np.ones(len(src), bool)
    inlier_truth[bad] = False
    assert (est.inliers & ~inlier_truth).sum() <= 3  # random outliers rarely fall within 5 cm
    assert est.inliers[inlier_truth].all()
    svd = svd_pose(src, tgt)
    assert np.abs(svd.transform - pose).max() > 0.05


def test_ransac_with_noise_is_close_and_deterministic():
    src, tgt, pose, _ = correspondences(seed=1, noise=0.01)
    a = ransac_pose(src, tgt, seed=7)
    b = ransac_pose(src, tgt, seed=7)
    np.testing.assert_array_equal(a.transform, b.transform)
    np.testing.assert_allclose(a.transform, pose, atol=0.01)


@pytest.mark.parametrize("k", [0, 1, 2])
def test_too_few_matches_fail_cleanly(k):
    src, tgt, *_ = correspondences(k=3, outliers=0)
    for estimator in (ransac_pose, svd_pose):
        est = estimator(src[:k], tgt[:k])
        assert not est.success and "too few" in est.reason
        np.testing.assert_array_equal(est.transform, np.eye(4))


def test_collinear_matches_fail_cleanly():
    line = np.linspace(0, 1, 30)[:, None] * np.array([1.0, 2.0, 3.0])
    for estimator in (ransac_pose, svd_pose):
        est = estimator(line, line + 1)
        assert not est.success


def test_exactly_three_matches():
    src, tgt, pose, _ = correspondences(k=3, outliers=0)
    np.testing.assert_allclose(ransac_pose(src, tgt).transform, pose, atol=1e-9)
