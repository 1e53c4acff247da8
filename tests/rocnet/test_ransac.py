import numpy as np
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from rocnet.config import PoseConfig
from rocnet.geometry import apply_transform, random_pose
from rocnet.metrics import pair_errors
from rocnet.normals import estimate_normals
from rocnet.ransac import (
    candidate_support,
    ransac_pose,
    refine_on_candidates,
    required_iterations,
    svd_pose,
)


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


def recovered(est, pose):
    return est.success and np.abs(est.transform - pose).max() < 1e-3


def test_more_rounds_recover_poses_from_few_right_matches_that_one_round_misses():
    # 8% right matches, as in low-overlap pairs: one round of 500 hypotheses draws an all-inlier
    # triple about 23% of the time, up to 10,000 hypotheses about 99% of the time.
    one = more = 0
    for seed in range(20):
        src, tgt, pose, _ = correspondences(seed=seed, outliers=0.92)
        one += recovered(ransac_pose(src, tgt, iters=500, seed=seed), pose)
        more += recovered(ransac_pose(src, tgt, iters=500, seed=seed, max_iters=10_000), pose)
    assert more >= 18 and one <= 10, (one, more)


def test_mostly_right_matches_stop_after_the_first_round():
    # Half right: the first 500 hypotheses already make an all-inlier draw near certain, so the
    # pose is the one-round pose, bit for bit, and costs no more.
    src, tgt, pose, _ = correspondences(seed=3, outliers=0.5)
    one = ransac_pose(src, tgt, seed=3)
    more = ransac_pose(src, tgt, seed=3, max_iters=10_000)
    np.testing.assert_array_equal(one.transform, more.transform)
    np.testing.assert_allclose(more.transform, pose, atol=1e-4)


def test_required_iterations_is_the_usual_bound():
    assert required_iterations(0.5, 0.999) == pytest.approx(np.log(0.001) / np.log(1 - 0.125))
    assert required_iterations(0.0, 0.999) == float("inf")
    assert required_iterations(1.0, 0.999) == 0


def test_a_budget_below_one_round_is_refused():
    with pytest.raises(ValueError, match="ransac_max_iters"):
        PoseConfig(ransac_iters=500, ransac_max_iters=100)
    with pytest.raises(ValueError, match="ransac_confidence"):
        PoseConfig(ransac_confidence=1.0)


def candidate_lists(seed=0, n=512, c=4, share=0.4):
    """A cloud, its true pose, and 4 candidate partners per point: for a ``share`` of the
    points the true one at a random place in the list, for the rest only wrong ones."""
    rng = np.random.default_rng(seed)
    pose = random_pose(rng)
    src = rng.uniform(-1, 1, size=(n, 3))
    tgt = apply_transform(src, pose) + rng.normal(scale=0.005, size=(n, 3))
    cand = rng.integers(0, n, size=(n, c))
    right = rng.random(n) < share
    cand[right, rng.integers(0, c, size=right.sum())] = np.flatnonzero(right)
    return src, tgt, cand, pose


def rotated_by(pose, degrees, axis=(0.0, 0.0, 1.0)):
    off = np.eye(4)
    off[:3, :3] = Rotation.from_rotvec(np.radians(degrees) * np.asarray(axis)).as_matrix()
    return pose @ off


def test_the_refit_on_candidates_turns_a_rough_pose_into_an_accurate_one():
    src, tgt, cand, pose = candidate_lists()
    rough = rotated_by(pose, 6.0)  # a RANSAC pose 6 degrees off: outside recall at 5
    refined = refine_on_candidates(src, tgt, cand, rough, 0.08, 10, (0.6, 0.4))
    before, _ = pair_errors(rough[None], pose[None])
    after, _ = pair_errors(refined[None], pose[None])
    assert before[0] > 5.9 and after[0] < 0.5
    # No rounds and no fractions: the pose comes back as it was.
    np.testing.assert_array_equal(refine_on_candidates(src, tgt, cand, rough, 0.08, 0), rough)


def test_the_refit_keeps_the_pose_when_too_few_candidates_are_near():
    src, tgt, cand, pose = candidate_lists(share=0.4)
    far = rotated_by(pose, 90.0, axis=(1.0, 0.0, 0.0))  # a wrong pose: almost nothing near
    out = refine_on_candidates(src, tgt, cand, far, 0.08, 10, (0.6, 0.4), min_pairs=400)
    np.testing.assert_array_equal(out, far)


def cut_ellipsoid(rng, n=1400, keep=0.7):
    """An independent sample of one ellipsoid's surface, cut by a random plane to ``keep``."""
    d = rng.normal(size=(n, 3))
    points = d / np.linalg.norm(d, axis=1, keepdims=True) * [1.0, 0.7, 0.5]
    side = points @ Rotation.random(random_state=rng).as_matrix()[0]
    return points[side <= np.quantile(side, keep)]


def test_the_point_to_plane_refits_are_more_precise_on_independent_low_overlap_samples():
    """Two independent samples of one surface, each cut by its own plane (the low-overlap
    protocol's geometry), with each point's 4 nearest partners under the true pose as its
    candidates: no partner coincides with its point, and near the cuts they all lie on one
    side. Kabsch follows those offsets; point-to-plane lets them slide along the surface, and
    the plane of both normals (``candidate_fit: symmetric``) does better than tgt's alone."""
    errors = {"point": [], "plane": [], "symmetric": []}
    for seed in range(10):
        rng = np.random.default_rng(seed)
        pose = random_pose(rng)
        src = cut_ellipsoid(rng)
        tgt = apply_transform(cut_ellipsoid(rng), pose)
        _, cand = cKDTree(tgt).query(apply_transform(src, pose), k=4)
        rough = rotated_by(pose, 6.0)
        normals = {"normals": estimate_normals(tgt, 0.15)}
        for fit, given in (
            ("point", {}),
            ("plane", normals),
            ("symmetric", {**normals, "src_normals": estimate_normals(src, 0.15)}),
        ):
            out = refine_on_candidates(src, tgt, cand, rough, 0.08, 10, (0.6, 0.4), **given)
            errors[fit].append(pair_errors(out[None], pose[None])[0][0])
    median = {fit: np.median(e) for fit, e in errors.items()}
    assert median["point"] > 1.0, errors  # the offsets' pull: over a degree off
    assert median["plane"] < 0.5 * median["point"], errors
    assert median["symmetric"] < 0.5 * median["plane"], errors
    for fit in ("plane", "symmetric"):
        assert sum(a > b for a, b in zip(errors["point"], errors[fit], strict=True)) >= 9, errors


def test_bad_refit_settings_are_refused():
    for field, value in (
        ("candidates", 0),
        ("candidate_iters", -1),
        ("candidate_threshold", 0),
        ("candidate_fit", "plain"),
    ):
        with pytest.raises(ValueError, match=field):
            PoseConfig(**{field: value})


def test_ranking_by_the_candidates_support_finds_the_pose_the_whole_assignment_agrees_on():
    """The wrong-basin failure of low-overlap pairs: among the K_c mutual best matches, more
    agree on a wrong pose (a twin: tgt holds a second, turned copy of the surface) than on the
    true one, while each point's few most likely partners hold its true partner far more often
    than its twin. Ranked by the matches' inliers RANSAC takes the twin; ranked by the
    candidates' support, the truth."""
    rng = np.random.default_rng(5)
    n, c = 512, 4
    pose = random_pose(rng)
    twin = rotated_by(pose, 120.0, axis=(1.0, 0.0, 0.0))
    src = rng.uniform(-1, 1, size=(n, 3))
    tgt = np.concatenate([apply_transform(src, pose), apply_transform(src, twin)])  # (2n, 3)
    cand = rng.integers(0, 2 * n, size=(n, c))
    right = rng.random(n) < 0.5
    cand[right, 0] = np.flatnonzero(right)
    by_twin = rng.random(n) < 0.15
    cand[by_twin, 1] = n + np.flatnonzero(by_twin)
    # K_c = 256 matches: 30 right, 50 the twin's, the rest random.
    rows = rng.permutation(n)[:256]
    cols = rng.integers(0, 2 * n, size=256)
    cols[:30] = rows[:30]
    cols[30:80] = n + rows[30:80]
    on_matches = ransac_pose(src[rows], tgt[cols], seed=0, max_iters=5000)
    on_support = ransac_pose(src[rows], tgt[cols], seed=0, max_iters=5000, support=(src, tgt[cand]))
    error = {
        k: pair_errors(e.transform[None], pose[None])[0][0]
        for k, e in (("matches", on_matches), ("support", on_support))
    }
    assert error["matches"] > 90 and error["support"] < 1e-3, error
    assert on_support.inliers[:30].all() and not on_support.inliers[30:80].any()
    assert candidate_support(src, tgt[cand], pose, 0.05) > 2 * candidate_support(
        src, tgt[cand], twin, 0.05
    )


def test_an_unknown_ransac_score_is_refused():
    with pytest.raises(ValueError, match="ransac_score"):
        PoseConfig(ransac_score="fitness")
