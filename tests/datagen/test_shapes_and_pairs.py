import numpy as np
import pytest

from datagen.pairs import PROTOCOLS, make_pair
from datagen.shapes import NUM_CATEGORIES, make_shape
from rocnet.geometry import apply_transform


def test_shapes_are_deterministic_and_inside_the_unit_sphere():
    for c in range(NUM_CATEGORIES):
        a, b = make_shape(c, seed=5, num_points=512), make_shape(c, seed=5, num_points=512)
        np.testing.assert_array_equal(a.points, b.points)
        r = np.linalg.norm(a.points, axis=1)
        assert r.max() == pytest.approx(1.0) and np.abs(a.points.mean(0)).max() < 1e-9
    assert not np.allclose(make_shape(0, 1).points, make_shape(0, 2).points)


def test_unknown_category_is_refused():
    with pytest.raises(ValueError, match="category"):
        make_shape(NUM_CATEGORIES, 0)


@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_pairs_follow_the_protocol_and_their_correspondences_are_right(protocol):
    rng = np.random.default_rng(0)
    pair = make_pair(make_shape(1, 0).points, protocol, rng)
    n = 1024 if protocol == "clean" else 768
    assert pair.src.shape == pair.tgt.shape == (n, 3)
    moved = apply_transform(pair.src[pair.corr[:, 0]], pair.transform)
    err = np.linalg.norm(moved - pair.tgt[pair.corr[:, 1]], axis=1)
    bound = 0.0 if protocol != "partial_noise" else 2 * np.sqrt(3) * 0.05
    assert err.max() <= bound + 1e-9
    assert len(np.unique(pair.corr[:, 0])) == len(pair.corr)  # one-to-one
    if protocol == "clean":
        assert len(pair.corr) == n
    else:
        assert 0.8 * n < len(pair.corr) < n  # PRNet's crops share most points


def test_a_shape_too_small_for_the_protocol_is_refused():
    with pytest.raises(ValueError, match="needs 1024"):
        make_pair(np.zeros((100, 3)), "clean", np.random.default_rng(0))
