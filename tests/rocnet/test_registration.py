import numpy as np
import pytest
import torch

from datagen.pairs import make_pair
from datagen.sources import load_generated
from rocnet import RoCNet, register
from rocnet.config import PoseConfig
from rocnet.geometry import apply_transform, object_radius, rotation_angle_deg
from rocnet.matching import mutual_max
from rocnet.registration import prepare, select_matches
from tests.helpers import TINY


def errors(pred, gt):
    rot = float(rotation_angle_deg(gt[:3, :3].T @ pred[:3, :3]))
    return rot, float(np.linalg.norm(gt[:3, 3] - pred[:3, 3]))


@pytest.mark.parametrize("ransac_score", ["matches", "candidates"])
def test_register_recovers_the_pose_of_the_trained_pair(overfit, ransac_score):
    pair = overfit.pair
    result = register(pair.src, pair.tgt, overfit.model, pose=PoseConfig(ransac_score=ransac_score))
    assert result.success, result.reason
    rot, trans = errors(result.transform, pair.transform)
    assert rot < 1.0 and trans < 0.01
    assert result.num_matches >= 100 and result.inlier_count >= 50
    assert set(result.timings) >= {"prepare", "network", "pose", "total"}
    # Matches index the input arrays, and the inliers really do align.
    moved = apply_transform(pair.src[result.src_indices[result.inliers]], pair.transform)
    assert np.linalg.norm(moved - pair.tgt[result.tgt_indices[result.inliers]], axis=1).max() < 0.06


def test_register_is_unit_free(overfit):
    """Clouds in millimetres register like the same clouds in metres."""
    pair = overfit.pair
    gt = pair.transform.copy()
    gt[:3, 3] *= 1000
    result = register(pair.src * 1000, pair.tgt * 1000, overfit.model)
    rot, trans = errors(result.transform, gt)
    assert result.success and rot < 1.0 and trans < 10.0
    assert result.scale == pytest.approx(
        1 / (1000 * np.linalg.norm(pair.src - pair.src.mean(0), axis=1).max())
    )


def test_svd_and_icp_options(overfit):
    pair = overfit.pair
    svd = register(pair.src, pair.tgt, overfit.model, estimator="svd")
    icp = register(pair.src, pair.tgt, overfit.model, icp=True)
    assert svd.success and icp.success and "icp" in icp.timings
    assert svd.network_pass == 1  # the paper's SVD ablation: one pass, no refit
    assert errors(icp.transform, pair.transform)[0] < 1.0


def test_network_passes_compose_into_the_input_frames(overfit):
    """Each pass after the first runs on src moved by the pose so far; the pose returned maps
    the input src onto the input tgt whatever the number of passes, and 0 is refused."""
    pair = overfit.pair
    for n in (1, 3):
        result = register(pair.src * 10, pair.tgt * 10, overfit.model, passes=n)
        assert result.success, result.reason
        gt = pair.transform.copy()
        gt[:3, 3] *= 10
        rot, trans = errors(result.transform, gt)
        assert rot < 1.0 and trans < 0.1, n
        assert 1 <= result.network_pass <= n
        assert result.to_dict()["network_pass"] == result.network_pass
    with pytest.raises(ValueError, match="passes"):
        register(pair.src, pair.tgt, overfit.model, passes=0)


def test_large_clouds_are_subsampled_and_indices_still_refer_to_the_input(overfit):
    rng = np.random.default_rng(0)
    pair = overfit.pair
    src = np.r_[pair.src, pair.src + rng.normal(scale=1e-3, size=pair.src.shape)]
    result = register(src, pair.tgt, overfit.model, num_points=150)
    assert result.src_indices.max() < len(src)
    assert len(np.unique(result.src_indices)) == len(result.src_indices)


def test_dustbins_taking_every_point_still_leave_matches_for_ransac():
    """Every point prefers its dustbin, so the paper's mutual max is empty; the K_c slots are
    filled with mutual best matches among real points, best first, and RANSAC gets them."""
    model = RoCNet(TINY).eval()
    with torch.no_grad():
        model.bin_score.fill_(100.0)
    src = np.random.default_rng(1).normal(size=(100, 3))
    with torch.no_grad():
        out = model(**prepare(src, src + 0.1, TINY).tensors())
    match, _ = mutual_max(out["log_assignment"])
    assert (match < 0).all()  # the paper's rule alone: nothing
    real, _ = mutual_max(out["log_assignment"], dustbins=False)
    available = int((real >= 0).sum())
    assert available >= 3
    rows, cols, scores = select_matches(out["log_assignment"], 16)
    assert len(rows) == len(set(rows)) == len(set(cols)) == min(16, available)
    assert np.all(np.diff(scores) <= 0)  # best first
    result = register(src, src + 0.1, model, top_k=16)
    assert result.num_matches == min(16, available)


def test_degenerate_matches_give_a_failed_result_not_a_crash():
    """Collinear clouds: every RANSAC triplet is degenerate -> a failed result, the identity
    transform and the reason."""
    model = RoCNet(TINY).eval()
    line = np.linspace(0, 1, 100)[:, None] * np.array([[1.0, 2.0, 3.0]])
    result = register(line, line + 0.1, model)
    assert not result.success and "collinear" in result.reason
    np.testing.assert_array_equal(result.transform, np.eye(4))


@pytest.mark.parametrize(
    "bad, message",
    [
        (np.full((50, 3), np.nan), "NaN"),
        (np.zeros((5, 3)), "at least"),
        (np.zeros((50, 2)), "shape"),
        (np.ones((50, 3)), "identical"),
        ([["a", "b", "c"]] * 50, "numeric"),
    ],
)
def test_bad_clouds_raise_value_errors_naming_the_argument(overfit, bad, message):
    good = overfit.pair.tgt
    with pytest.raises(ValueError, match=message) as e:
        register(bad, good, overfit.model)
    assert str(e.value).startswith("src")
    with pytest.raises(ValueError, match="tgt"):
        register(good, bad, overfit.model)


def test_unknown_option_is_a_value_error(overfit):
    with pytest.raises(ValueError, match="unknown option"):
        register(overfit.pair.src, overfit.pair.tgt, overfit.model, ransac_iterations=10)


def test_every_result_says_how_well_the_clouds_fit():
    """Open3D's fitness and inlier RMSE of the returned transform, in the input's units: high
    fitness and an RMSE under the threshold for a right pose, far lower fitness for a wrong one;
    and the share of the K_c matches RANSAC kept."""
    import open3d as o3d

    from rocnet.pretrained import load_pretrained

    shape = load_generated(1, seed=11)[0][0]
    pair = make_pair(shape.points, "partial_noise", np.random.default_rng(11))
    scale = 250.0  # millimetres, say: the quality must come back in the input's units
    src, tgt = pair.src * scale, pair.tgt * scale
    result = register(src, tgt, load_pretrained())
    assert result.success
    assert result.fitness > 0.6
    assert 0 < result.inlier_rmse < result.threshold
    assert 0 < result.match_inlier_ratio <= 1
    a = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(src))
    b = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(tgt))
    theirs = o3d.pipelines.registration.evaluate_registration(
        a, b, result.threshold, result.transform
    )
    assert abs(theirs.fitness - result.fitness) < 0.05  # the same measure, before thinning
    # Another shape: no rigid pose fits it. (A cyclic swap of the axes is only a 120-degree
    # turn, which the shipped v8 registers.)
    other = make_pair(
        load_generated(2, seed=11)[0][1].points, "partial_noise", np.random.default_rng(11)
    )
    wrong = register(src, other.tgt * scale, load_pretrained())
    assert wrong.fitness < result.fitness - 0.2
    summary = result.to_dict()
    assert {"fitness", "inlier_rmse", "threshold", "match_inlier_ratio"} <= set(summary)


def test_success_means_a_pose_that_passes_the_quality_thresholds():
    """A found pose below min_fitness or min_match_inliers is returned, but not a success, and
    the reason names the test it failed; the defaults (docs/evaluation.md) pass a right pose and
    fail a wrong one."""
    from rocnet.pretrained import load_pretrained

    model = load_pretrained()
    shape = load_generated(1, seed=11)[0][0]
    pair = make_pair(shape.points, "partial_noise", np.random.default_rng(11))
    right = register(pair.src, pair.tgt, model)
    assert right.success and right.pose_found and right.reason == ""
    strict = register(pair.src, pair.tgt, model, pose=PoseConfig(min_fitness=0.999))
    assert strict.pose_found and not strict.success and "min_fitness" in strict.reason
    np.testing.assert_allclose(strict.transform, right.transform)  # the pose is still there
    picky = register(pair.src, pair.tgt, model, pose=PoseConfig(min_match_inliers=1.0))
    assert not picky.success and "min_match_inliers" in picky.reason
    assert strict.to_dict()["pose_found"] is True
    other = make_pair(
        load_generated(2, seed=11)[0][1].points, "partial_noise", np.random.default_rng(11)
    )
    wrong = register(pair.src, other.tgt, model)  # another shape: no rigid pose fits it
    assert not wrong.success


def test_the_fpfh_fallback_takes_over_only_where_the_network_pose_is_not_reliable():
    """PoseConfig.fallback="fpfh" (the default): an untrained network's pose (one pass) fails
    its quality tests, and FPFH + RANSAC on the same clouds registers the pair instead, the
    result saying so and the matches still the network's; a reliable pose (the same network's
    in three passes, on this easy pair) is returned as without the fallback."""
    shape = load_generated(1, seed=11)[0][0]
    pair = make_pair(shape.points, "partial_noise", np.random.default_rng(11))
    torch.manual_seed(0)
    untrained = RoCNet(TINY).eval()
    alone = register(pair.src, pair.tgt, untrained, passes=1, fallback="none")
    helped = register(pair.src, pair.tgt, untrained, passes=1)
    assert not alone.success and alone.pose_source == "rocnet"
    assert helped.success and helped.pose_source == "fpfh", helped.reason
    assert errors(helped.transform, pair.transform)[0] < 5.0
    assert helped.fitness > alone.fitness and "fallback" in helped.timings
    np.testing.assert_array_equal(helped.src_indices, alone.src_indices)
    assert helped.to_dict()["pose_source"] == "fpfh"
    right = register(pair.src, pair.tgt, untrained, passes=3, fallback="none")
    kept = register(pair.src, pair.tgt, untrained, passes=3)
    assert kept.success and kept.pose_source == "rocnet" and "fallback" not in kept.timings
    np.testing.assert_array_equal(kept.transform, right.transform)
    with pytest.raises(ValueError, match="fallback: none or fpfh"):
        register(pair.src, pair.tgt, untrained, fallback="icp")
    with pytest.raises(ValueError, match="fallback_min_match_inliers"):
        register(pair.src, pair.tgt, untrained, fallback_min_match_inliers=1.5)


def test_the_fallback_refuses_fpfh_poses_that_its_own_matches_do_not_support():
    """On virtual scans of organic shapes (smooth, without the surface detail FPFH needs) FPFH +
    RANSAC often finds a wrong pose that fits the clouds better than an unreliable network
    pose. Without the gate on FPFH's own matches (``fallback_min_match_inliers=0``) the fallback
    takes such poses; with the default gate it takes none of them, and still takes a right one.
    The network is untrained, so every network pose here is wrong and unreliable."""
    from datagen.shapes import make_shape

    torch.manual_seed(0)
    untrained = RoCNet(TINY).eval()
    taken = {0.0: [], 0.08: []}  # (right?) of each FPFH pose taken, per gate
    for i in range(6):
        shape = make_shape(i, 500 + i, 16384, "organic")
        pair = make_pair(shape.points, "virtual_scan", np.random.default_rng(i))
        radius = object_radius(pair.src)
        for gate, kept in taken.items():
            r = register(pair.src, pair.tgt, untrained, passes=1, fallback_min_match_inliers=gate)
            if r.pose_source == "fpfh":
                rot, trans = errors(r.transform, pair.transform)
                kept.append(rot < 5.0 and trans < 0.05 * radius)
    assert taken[0.0].count(False) >= 2, taken  # the wrong poses the gate is there for
    assert taken[0.08].count(False) == 0 and taken[0.08].count(True) >= 1, taken


def test_rotation_search_registers_a_scan_turned_beyond_the_training_range():
    """A virtual scan of an organic shape turned 153 degrees (pair 36 of a validation set at any
    rotation, session 23: datagen-val-organic-scans.yaml with source.count=64 source.seed=23000
    seed=23001 params.turn_deg=180 shard_size=64, remade here). The shipped model saw turns of up
    to 90 degrees beyond the pose, and alone ends 166 degrees off with 12% of its matches as
    inliers, under ``rotation_gate``: so src is tried in the 24 orientations of a cube, a turned
    pose is kept with more than ``rotation_margin`` times the inliers, and mapped back to the
    input frames."""
    from datagen.pairs import ProtocolParams
    from datagen.sources import generated_shapes
    from rocnet.registration import trial_rotations

    cube = trial_rotations()
    assert cube.shape == (24, 3, 3) and np.allclose(cube[0], np.eye(3))
    assert np.allclose(np.linalg.det(cube), 1.0)
    assert len({tuple(np.round(c, 6).ravel()) for c in cube}) == 24

    shape = generated_shapes(range(55, 56), seed=23000, num_points=16384, family="organic")[0]
    pair = make_pair(
        shape.points,
        "virtual_scan",
        np.random.default_rng([430993369, 36]),
        ProtocolParams(num_points=768, turn_deg=180),
    )
    plain = register(pair.src, pair.tgt)
    assert rotation_angle_deg(plain.transform[:3, :3].T @ pair.transform[:3, :3]) > 90
    assert plain.match_inlier_ratio < PoseConfig().rotation_gate
    result = register(pair.src, pair.tgt, rotation_search=True)
    assert result.success, result.reason
    assert result.orientations == 24
    assert rotation_angle_deg(result.transform[:3, :3].T @ pair.transform[:3, :3]) < 2.0
    assert np.linalg.norm(result.transform[:3, 3] - pair.transform[:3, 3]) < 0.02


def test_rotation_search_keeps_a_right_pose_over_a_symmetric_twin():
    """A turned virtual scan of a primitive shape (validation pair 49 of
    datagen-val-large-scans.yaml's first shard, remade here) that the shipped model registers
    within a degree. Searching always (``rotation_gate=1``), the 23 other orientations run and
    the right pose stays; with the default gate (0.4, below the pose's inlier share) the search
    does not run at all. The margin's rule itself: a searched pose with 1.17 times the RANSAC
    inliers (what v15 to v18 found here, a twin turned 180 degrees) replaces the pose of src as
    given without a margin, and not with the default 1.5; any pose replaces no pose."""
    from datagen.pairs import ProtocolParams
    from datagen.sources import generated_shapes
    from rocnet.ransac import PoseEstimate
    from rocnet.registration import NetworkPass, search_keeps

    for bad in ({"rotation_margin": 0.9}, {"rotation_gate": 0.0}, {"rotation_gate": 1.5}):
        with pytest.raises(ValueError, match=next(iter(bad))):
            PoseConfig(**bad)
    shape = generated_shapes(range(159, 160), seed=5000, num_points=16384)[0]
    pair = make_pair(
        shape.points,
        "virtual_scan",
        np.random.default_rng([4248394379, 49]),
        ProtocolParams(num_points=768, turn_deg=90),
    )

    def off(result) -> float:
        return float(rotation_angle_deg(result.transform[:3, :3].T @ pair.transform[:3, :3]))

    plain = register(pair.src, pair.tgt)
    assert plain.success and off(plain) < 1.0
    assert plain.match_inlier_ratio > 0.5
    searched = register(pair.src, pair.tgt, rotation_search=True, rotation_gate=1.0)
    assert off(searched) < 1.0 and searched.orientations == 24 and plain.orientations == 1
    gated = register(pair.src, pair.tgt, rotation_search=True)
    assert np.array_equal(gated.transform, plain.transform) and gated.orientations == 1
    assert gated.to_dict()["orientations"] == 1

    def network_pass(inliers: int, success: bool = True) -> NetworkPass:
        mask = np.arange(256) < inliers
        estimate = PoseEstimate(np.eye(4), mask, success)
        return NetworkPass(np.eye(4), np.arange(256), np.arange(256), np.ones(256), estimate)

    given, twin = network_pass(150), network_pass(176)  # 1.17 times the inliers
    assert search_keeps(given, twin, PoseConfig(rotation_margin=1.0))
    assert not search_keeps(given, twin, PoseConfig())
    assert search_keeps(network_pass(0, success=False), network_pass(20), PoseConfig())


def test_icp_keeps_a_right_pose_right_on_a_thin_flat_object():
    """A plate 4% of its length thick: point-to-plane ICP from the true pose must stay there.
    With normals over 0.3 of the radius (the default until session 16) the plate's two faces
    and its rim blur into one normal, and ICP slid 20 to 90 degrees away on most draws."""
    import open3d as o3d

    from rocnet.geometry import sample_surface
    from rocnet.registration import icp_refine, normaliser

    mesh = o3d.geometry.TriangleMesh.create_box(1.4, 0.8, 0.04).translate((-0.7, -0.4, -0.02))
    plate = sample_surface(
        np.asarray(mesh.vertices), np.asarray(mesh.triangles), 10_000, np.random.default_rng(0)
    )
    errors = []
    for i in range(6):
        pair = make_pair(plate, "partial_noise", np.random.default_rng(i))
        to_src, to_tgt, _ = normaliser(pair.src, pair.tgt)  # register()'s frame
        truth = to_tgt @ pair.transform @ np.linalg.inv(to_src)
        src, tgt = apply_transform(pair.src, to_src), apply_transform(pair.tgt, to_tgt)
        refined = icp_refine(src, tgt, truth, PoseConfig())
        errors.append(rotation_angle_deg(refined[:3, :3] @ truth[:3, :3].T))
    assert np.median(errors) < 1.5 and max(errors) < 10, np.round(errors, 2)
