import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from rocnet.geometry import make_transform
from rocnet.metrics import (
    SelfMaps,
    matching_metrics,
    pair_errors,
    registration_metrics,
    symmetric_errors,
)


def pose(z_deg=0.0, t=(0, 0, 0)):
    return make_transform(Rotation.from_euler("z", z_deg, degrees=True).as_matrix(), np.array(t))


def test_identity_gives_zero_error_and_full_recall():
    m = registration_metrics(np.stack([np.eye(4)] * 3), np.stack([np.eye(4)] * 3))
    assert all(m[k] == 0 for k in ("rmse_r", "mae_r", "rmse_t", "mae_t", "rot_err_mean"))
    assert m["recall_1deg_0.01"] == 1.0 and m["recall_5deg_0.05"] == 1.0


def test_hand_computed_errors():
    # Pair 1: 10 degrees about z, exact translation. Pair 2: exact rotation, t off by (0.3, 0, 0.4).
    pred = np.stack([pose(10), pose(0, (0.3, 0, 0.4))])
    gt = np.stack([pose(0), pose(0)])
    rot, trans = pair_errors(pred, gt)
    np.testing.assert_allclose(rot, [10.0, 0.0], atol=1e-6)
    np.testing.assert_allclose(trans, [0.0, 0.5], atol=1e-12)
    m = registration_metrics(pred, gt)
    # Euler (z, y, x) differences: (10, 0, 0) and (0, 0, 0): 6 entries.
    assert m["rmse_r"] == pytest.approx(np.sqrt(100 / 6))
    assert m["mae_r"] == pytest.approx(10 / 6)
    assert m["rmse_t"] == pytest.approx(np.sqrt((0.09 + 0.16) / 6))
    assert m["mae_t"] == pytest.approx(0.7 / 6)
    assert m["rot_err_mean"] == pytest.approx(5.0)
    assert m["rot_err_median"] == pytest.approx(5.0)
    assert m["trans_err_mean"] == pytest.approx(0.25)
    assert m["recall_5deg_0.05"] == 0.0
    assert (
        registration_metrics(np.stack([pose(4, (0, 0.04, 0))]), np.stack([pose(0)]))[
            "recall_5deg_0.05"
        ]
        == 1.0
    )


def test_bad_shapes_are_refused():
    with pytest.raises(ValueError, match="4, 4"):
        registration_metrics(np.eye(4), np.eye(4))


def test_matching_metrics_hand_computed():
    gt = np.array([0, 1, 2, -1, -1])
    pred = np.array([0, 2, -1, -1, 3])  # 1 correct, 1 wrong, 1 missed, 1 right reject, 1 false
    m = matching_metrics(pred, gt)
    assert m["precision"] == pytest.approx(1 / 3)
    assert m["recall"] == pytest.approx(1 / 3)
    assert m["accuracy"] == pytest.approx(2 / 5)
    assert m["f1"] == pytest.approx(1 / 3)


def box_surface(rng, knob: bool = False, n: int = 2048) -> np.ndarray:
    """Samples of a 1 x 0.6 x 0.3 box's surface, centred at the origin; ``knob``: with a small
    box on one corner."""
    import open3d as o3d

    from rocnet.geometry import sample_surface

    mesh = o3d.geometry.TriangleMesh.create_box(1.0, 0.6, 0.3).translate((-0.5, -0.3, -0.15))
    if knob:
        mesh += o3d.geometry.TriangleMesh.create_box(0.3, 0.3, 0.3).translate((0.35, 0.15, 0.0))
    return sample_surface(np.asarray(mesh.vertices), np.asarray(mesh.triangles), n, rng)


def test_a_symmetric_twin_is_right_up_to_symmetry_and_only_for_a_symmetric_shape():
    rng = np.random.default_rng(0)
    gt = make_transform(Rotation.random(random_state=1).as_matrix(), np.array([0.3, -0.2, 0.1]))
    half_turn = pose(180.0)  # a box centred at the origin maps onto itself
    box = box_surface(rng)
    rot, _ = pair_errors((gt @ half_turn)[None], gt[None])
    assert rot[0] > 179  # the plain metric counts the twin as wrong
    s_rot, s_trans = symmetric_errors(gt @ half_turn, gt, box)
    assert s_rot < 1.0 and s_trans < 0.01
    # the shape's self-maps built once (as the evaluator does per pair) answer alike
    maps = SelfMaps(box)
    assert symmetric_errors(gt @ half_turn, gt, maps) == (s_rot, s_trans)
    assert symmetric_errors(gt, gt, maps)[0] < 1e-3
    # A knob on one corner breaks the symmetry: the same pose is then wrong either way.
    knobbed = box_surface(rng, knob=True)
    s_rot, _ = symmetric_errors(gt @ half_turn, gt, knobbed)
    assert s_rot > 179
    # A near pose of the asymmetric shape keeps (about) its plain error: no twin to borrow from.
    near = gt @ make_transform(Rotation.from_rotvec([0, 0.06, 0.04]).as_matrix(), np.zeros(3))
    rot, _ = pair_errors(near[None], gt[None])
    s_rot, _ = symmetric_errors(near, gt, knobbed)
    assert rot[0] - 1.0 < s_rot <= rot[0]


def test_self_maps_need_a_shape():
    with pytest.raises(ValueError, match="at least 6 shape points"):
        SelfMaps(np.zeros((4, 3)))
