import numpy as np
import open3d as o3d
import pytest
from scipy.spatial import cKDTree
from scipy.spatial.transform import Rotation

from datagen.pairs import PROTOCOLS, ProtocolParams, make_pair
from datagen.shapes import (
    FAMILIES,
    NUM_CATEGORIES,
    composite_blobs,
    composite_surface,
    make_shape,
)
from rocnet.geometry import apply_transform, rotation_angle_deg


@pytest.mark.parametrize("family", list(FAMILIES))
def test_shapes_are_deterministic_and_inside_the_unit_sphere(family):
    for c in range(NUM_CATEGORIES):
        a, b = make_shape(c, 5, 512, family), make_shape(c, 5, 512, family)
        np.testing.assert_array_equal(a.points, b.points)
        r = np.linalg.norm(a.points, axis=1)
        assert r.max() == pytest.approx(1.0) and np.abs(a.points.mean(0)).max() < 1e-9
    one, two = make_shape(0, 1, family=family), make_shape(0, 2, family=family)
    assert not np.allclose(one.points, two.points)
    names = {
        "primitives": "gen00",
        "organic": "org00",
        "sculpted": "scu00",
        "detailed": "det00",
        "composite": "cmp00",
    }
    assert one.name == names[family]
    if family != "primitives":  # the same category and seed in another family: another shape
        assert not np.allclose(one.points, make_shape(0, 1).points)


def test_unknown_category_or_family_is_refused():
    with pytest.raises(ValueError, match="category"):
        make_shape(NUM_CATEGORIES, 0)
    with pytest.raises(ValueError, match="family.*rocks.*organic"):
        make_shape(0, 0, family="rocks")


def fit_under_turns(points: np.ndarray, radius: float = 0.03) -> float:
    """How well the shape fits itself turned by 10 to 180 degrees about a principal axis, at
    best: the share of one half of its points within ``radius`` of the other half (two
    independent samples) after the turn, over the same share unturned. 1 when a turn maps the
    shape onto itself, as a vase's about its axis."""
    half = len(points) // 2
    a, b = points[:half] - points.mean(0), points[half:] - points.mean(0)
    tree = cKDTree(b)
    unturned = np.mean(tree.query(a)[0] < radius)
    axes = np.linalg.eigh(a.T @ a)[1].T
    turns = [Rotation.from_rotvec(x * np.radians(t)) for x in axes for t in (10, 20, 45, 90, 180)]
    return max(np.mean(tree.query(a @ q.as_matrix().T)[0] < radius) for q in turns) / unturned


@pytest.mark.parametrize("family", ["organic", "sculpted", "detailed", "composite"])
def test_organic_shapes_have_no_symmetry_a_pose_could_hide_behind(family):
    """Every turn of 10 degrees or more about a principal axis loses an organic, sculpted,
    detailed or composite shape at least a tenth of its fit to itself, so the fit can tell a
    wrong pose from the right one; a vase turned about its axis loses nothing."""
    fits = [fit_under_turns(make_shape(c, 9, 8192, family).points) for c in range(24)]
    assert max(fits) < 0.9
    g = np.random.default_rng(0).uniform(size=(8192, 2)) * [2 * np.pi, 1]
    vase = np.c_[np.cos(g[:, 0]), np.sin(g[:, 0]), g[:, 1] - 0.5]  # a cylinder's wall
    assert fit_under_turns(vase) > 0.97


def largest_plane_share(points: np.ndarray) -> float:
    """The share of the points within 0.005 of the plane that holds the most of them (Open3D's
    RANSAC plane fit, run to its iteration cap)."""
    cloud = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(points))
    _, on_plane = cloud.segment_plane(0.005, 3, 10_000, probability=1.0)
    return len(on_plane) / len(points)


def test_sculpted_shapes_have_flat_faces_that_organic_ones_lack():
    """Each sculpted shape is cut flat somewhere: one plane holds at least 7% of its surface.
    On an organic shape of the same category and seed no plane holds 6%."""
    for c in range(NUM_CATEGORIES):
        assert largest_plane_share(make_shape(c, 9, 2048, "sculpted").points) > 0.07, c
        assert largest_plane_share(make_shape(c, 9, 2048, "organic").points) < 0.06, c


def surface_variation(points: np.ndarray, k: int = 24) -> float:
    """The median over points of the smallest PCA eigenvalue's share in the point's ``k``
    neighbours: 0 on a plane, larger where the surface bends within the neighbourhood."""
    _, idx = cKDTree(points).query(points, k=k)
    nb = points[idx] - points[idx].mean(1, keepdims=True)
    ev = np.linalg.eigvalsh(np.einsum("nki,nkj->nij", nb, nb))
    return float(np.median(ev[:, 0] / ev.sum(1)))


def test_detailed_shapes_are_the_organic_ones_with_fine_relief():
    """A detailed shape is the organic shape of its category and seed, within 0.03 radii at the
    median (its three folds add 0.09 radii at most, 0.025 on average), and rougher at the scale
    of 24 neighbours in 8,192 points (about 0.05 radii): at least 1.5 times the surface
    variation (1.7 to 3.2 measured)."""
    for c in range(NUM_CATEGORIES):
        organic = make_shape(c, 9, 8192, "organic").points
        detailed = make_shape(c, 9, 8192, "detailed").points
        assert np.median(cKDTree(organic).query(detailed)[0]) < 0.03, c
        assert surface_variation(detailed) > 1.5 * surface_variation(organic), c


def test_composite_shapes_are_the_surface_of_their_parts_union():
    """A composite shape is a body with 2 to 5 parts that all show (each holds at least 1% of
    the surface points; 1.5% to 12% measured for the smallest), and only the union's outer
    surface: no point lies inside another part or the body, and every point lies on one of them
    (within 0.01 of its radius)."""
    for c in range(NUM_CATEGORIES):
        blobs = composite_blobs(c, 9)
        assert 3 <= len(blobs) <= 6, c
        points = composite_surface(blobs, 8192, np.random.default_rng(c))
        on = []
        for b in blobs:
            q = (points - b.centre) / b.stretch
            length = np.linalg.norm(q, axis=1)
            r = b.radius(q / length[:, None])
            assert not np.any(length < 0.99 * r), c  # inside the blob
            on.append(np.abs(length - r) < 0.01 * r)
        on = np.array(on)
        assert on.any(0).all(), c
        assert on.mean(1).min() > 0.01, c


def correspondence_error(pair):
    moved = apply_transform(pair.src[pair.corr[:, 0]], pair.transform)
    return np.linalg.norm(moved - pair.tgt[pair.corr[:, 1]], axis=1)


@pytest.mark.parametrize("protocol", [p for p in PROTOCOLS if not p.startswith("virtual_scan")])
def test_pairs_follow_the_protocol_and_their_correspondences_are_right(protocol):
    rng = np.random.default_rng(0)
    p = ProtocolParams()
    pair = make_pair(make_shape(1, 0).points, protocol, rng)
    n = {"clean": 1024, "low_overlap": 717, "low_overlap_independent": 717}.get(protocol, 768)
    assert pair.src.shape == pair.tgt.shape == (n, 3)
    assert len(np.unique(pair.corr[:, 0])) == len(pair.corr) == len(np.unique(pair.corr[:, 1]))
    err = correspondence_error(pair)
    noisy = protocol not in ("clean", "partial")
    if protocol in ("independent", "low_overlap_independent"):
        assert err.max() < p.match_radius  # mutual nearest neighbours under the radius
    else:  # provenance: exact, up to the two clipped noises
        assert err.max() <= (2 * np.sqrt(3) * p.noise_clip if noisy else 1e-9)
    if protocol == "clean":
        assert len(pair.corr) == n
    elif protocol in ("partial", "partial_noise"):
        assert 0.8 * n < len(pair.corr) < n  # PRNet's crops share most points
    elif protocol.startswith("low_overlap"):
        assert len(pair.corr) < 0.75 * n  # two independent planes: much less overlap


def test_protocol_statistics_over_many_pairs():
    rng = np.random.default_rng(1)
    points = make_shape(2, 0).points
    noise, angles, trans = [], [], []
    for _ in range(200):
        pair = make_pair(points, "partial_noise", rng)
        euler = Rotation.from_matrix(pair.transform[:3, :3]).as_euler("zyx", degrees=True)
        angles.append(euler)
        trans.append(pair.transform[:3, 3])
        noise.append(
            pair.tgt[pair.corr[:, 1]] - apply_transform(pair.src[pair.corr[:, 0]], pair.transform)
        )
    angles, trans, noise = np.array(angles), np.array(trans), np.concatenate(noise)
    assert angles.min() >= 0 and angles.max() <= 45
    assert np.abs(trans).max() <= 0.5
    # n_tgt - R n_src: a component of n_tgt is within the clip, |R n_src| within sqrt(3) clips.
    assert np.abs(noise).max() <= 0.05 + np.sqrt(3) * 0.05
    assert 0.012 < noise.std() < 0.016  # sqrt(2) * 0.01, slightly reduced by clipping


def test_a_shape_too_small_for_the_protocol_is_refused():
    with pytest.raises(ValueError, match="needs 1024"):
        make_pair(np.zeros((100, 3)), "clean", np.random.default_rng(0))
    with pytest.raises(ValueError, match="needs 2048"):
        make_pair(np.zeros((1500, 3)), "independent", np.random.default_rng(0))


def test_a_turned_target_keeps_its_matches_and_turns_the_pair_by_up_to_turn_deg():
    points = make_shape(3, 0).points
    plain, turned = ProtocolParams(), ProtocolParams(turn_deg=90.0)
    extra = []
    for i in range(40):
        a = make_pair(points, "partial_noise", np.random.default_rng(i), plain)
        b = make_pair(points, "partial_noise", np.random.default_rng(i), turned)
        np.testing.assert_array_equal(a.src, b.src)  # the same pair, then turned
        np.testing.assert_array_equal(a.corr, b.corr)
        np.testing.assert_allclose(correspondence_error(a), correspondence_error(b), atol=1e-5)
        np.testing.assert_allclose(b.tgt.mean(0), a.tgt.mean(0), atol=1e-5)  # about its centroid
        extra.append(rotation_angle_deg(b.transform[:3, :3] @ a.transform[:3, :3].T))
        assert b.meta["turn_deg"] == 90.0
    assert max(extra) <= 90.0 + 1e-6 and min(extra) < 30 and max(extra) > 60


def test_a_turn_beyond_half_a_circle_is_refused():
    with pytest.raises(ValueError, match="turn_deg must be in"):
        make_pair(
            make_shape(1, 0).points, "clean", np.random.default_rng(0), ProtocolParams(turn_deg=200)
        )


def test_params_a_protocol_cannot_use_are_refused_naming_the_key():
    """A partial crop of more points than the cloud has, or a plane that keeps more than all of
    it, is refused with the key named, not deep inside numpy."""
    points, rng = make_shape(1, 0).points, np.random.default_rng(0)
    small = ProtocolParams(num_points=512)  # partial_points stays 768
    with pytest.raises(ValueError, match=r"partial_points \(768\) must be at most .*\(512\)"):
        make_pair(points, "partial_noise", rng, small)
    assert len(make_pair(points, "low_overlap", rng, small).src) == round(0.7 * 512)
    with pytest.raises(ValueError, match="params.keep_ratio must be in"):
        ProtocolParams(keep_ratio=1.5)
