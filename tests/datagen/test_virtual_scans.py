"""The virtual-scan protocol: what each camera sees, how much two views share, and their truth."""

import numpy as np
import pytest

from datagen.pairs import ProtocolParams, make_pair, scan_view, virtual_scan_pair
from datagen.shapes import make_shape
from rocnet.geometry import apply_transform


def unit_sphere(n: int, seed: int = 0) -> np.ndarray:
    v = np.random.default_rng(seed).normal(size=(n, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def test_each_view_is_the_front_of_the_object_seen_from_its_camera():
    """On a unit sphere a camera at distance D sees the cap p . d >= 1 / D; nothing from behind
    it, and nothing beyond the grazing angle (no noise, no outliers here)."""
    p = ProtocolParams(num_points=256, scan_noise=0.0, outlier_ratio=0.0, max_translation=0.0)
    points = unit_sphere(8192)
    rng = np.random.default_rng(0)
    for _ in range(6):
        pair = virtual_scan_pair(points, rng, p)
        src, tgt = pair.src, apply_transform(pair.tgt, np.linalg.inv(pair.transform))
        for cloud, camera in zip((src, tgt), pair.meta["cameras"], strict=True):
            camera = np.asarray(camera)
            d = camera / np.linalg.norm(camera)
            assert (cloud @ d).min() > 1 / np.linalg.norm(camera) - 0.02  # the visible cap
            ray = (cloud - camera) / np.linalg.norm(cloud - camera, axis=1, keepdims=True)
            incidence = np.degrees(np.arccos(np.abs(np.einsum("ij,ij->i", ray, cloud))))
            assert incidence.max() <= p.grazing_deg + 2.0  # PCA normals vs the true (p itself)
        # Independent sampling: no point of one view is a point of the other.
        gap = np.linalg.norm(src[:, None] - tgt[None], axis=-1).min()
        assert gap > 1e-6


def test_overlap_follows_the_view_angle_and_stays_in_range():
    p = ProtocolParams(num_points=512)
    points = make_shape(3, 5, num_points=16384).points
    rng = np.random.default_rng(1)
    pairs = [virtual_scan_pair(points, rng, p) for _ in range(30)]
    angles = np.array([q.meta["view_angle_deg"] for q in pairs])
    overlap = np.array([q.meta["overlap"] for q in pairs])
    assert angles.min() >= p.view_angle_min and angles.max() <= p.view_angle_max
    assert overlap.min() >= p.min_overlap and overlap.max() <= 1.0
    assert np.corrcoef(angles, overlap)[0, 1] < -0.5  # further apart, less in common
    assert overlap[angles < 50].mean() > overlap[angles > 90].mean() + 0.2


def test_ground_truth_is_mutual_nearest_within_the_radius_under_the_true_pose():
    p = ProtocolParams(num_points=512)
    points = make_shape(7, 2, num_points=16384).points
    pair = make_pair(points, "virtual_scan", np.random.default_rng(2), p)
    assert pair.src.shape == pair.tgt.shape == (512, 3)
    moved = apply_transform(pair.src[pair.corr[:, 0]], pair.transform)
    err = np.linalg.norm(moved - pair.tgt[pair.corr[:, 1]], axis=1)
    assert len(pair.corr) > 20
    assert err.max() < pair.meta["match_radius"]
    assert len(np.unique(pair.corr[:, 0])) == len(pair.corr) == len(np.unique(pair.corr[:, 1]))
    # A wrong pose would break them: the truth is tied to this transform.
    shifted = apply_transform(pair.src[pair.corr[:, 0]], pair.transform) + 0.2
    assert np.median(np.linalg.norm(shifted - pair.tgt[pair.corr[:, 1]], axis=1)) > 0.1


def test_noise_lies_along_the_view_ray_and_outliers_are_a_small_share():
    p = ProtocolParams(num_points=512, outlier_ratio=0.0, scan_noise=0.01, max_translation=0.0)
    points = unit_sphere(16384, seed=3)
    pair = virtual_scan_pair(points, np.random.default_rng(4), p)
    # On a unit sphere, range noise along the ray moves points off the surface radially-ish.
    radial = np.linalg.norm(pair.src, axis=1) - 1.0
    assert 0.004 < radial.std() < 0.012
    noisy = virtual_scan_pair(
        points,
        np.random.default_rng(4),
        ProtocolParams(num_points=512, outlier_ratio=0.1, max_translation=0.0),
    )
    off = np.abs(np.linalg.norm(noisy.src, axis=1) - 1.0) > 0.05
    assert 0.03 < off.mean() < 0.15


def test_cut_views_are_whole_views_cut_by_a_plane_and_share_less():
    """virtual_scan_low_overlap with keep_ratio 0.7 at 512 points draws the same cameras and
    the same 732 returns per view as virtual_scan at 732 points (one seed), then keeps the 512
    of each view furthest along its own random normal; the truth holds under the pose."""
    p = ProtocolParams(num_points=512, keep_ratio=0.7)
    points = make_shape(4, 3, num_points=16384, family="organic").points
    kept, whole_overlap = [], []
    for seed in range(6):
        cut = make_pair(points, "virtual_scan_low_overlap", np.random.default_rng(seed), p)
        whole = make_pair(
            points, "virtual_scan", np.random.default_rng(seed), ProtocolParams(num_points=732)
        )
        assert cut.protocol == cut.meta["protocol"] == "virtual_scan_low_overlap"
        assert cut.src.shape == cut.tgt.shape == (512, 3)
        assert cut.meta["cameras"] == whole.meta["cameras"]
        views = whole.src, apply_transform(whole.tgt, np.linalg.inv(whole.transform))
        cuts = cut.src, apply_transform(cut.tgt, np.linalg.inv(cut.transform))
        for view, cloud, normal in zip(views, cuts, cut.meta["crop_normals"], strict=True):
            side = (view - view.mean(0)) @ np.asarray(normal)
            furthest = view[np.sort(np.argsort(-side)[:512])]
            np.testing.assert_allclose(np.sort(cloud, axis=0), np.sort(furthest, axis=0), atol=1e-5)
        moved = apply_transform(cut.src[cut.corr[:, 0]], cut.transform)
        err = np.linalg.norm(moved - cut.tgt[cut.corr[:, 1]], axis=1)
        assert err.max() < cut.meta["match_radius"]
        kept.append(cut.meta["kept_overlap"])
        whole_overlap.append(whole.meta["overlap"])
    assert 0 < np.median(kept) < np.median(whole_overlap)


def test_the_cut_share_must_be_a_share():
    with pytest.raises(ValueError, match="keep_ratio"):
        virtual_scan_pair(unit_sphere(8192), np.random.default_rng(0), ProtocolParams(), 1.5)


def test_a_sample_too_sparse_for_two_views_is_refused():
    with pytest.raises(ValueError, match="virtual_scan needs"):
        make_pair(unit_sphere(1000), "virtual_scan", np.random.default_rng(0))


def test_even_density_spreads_returns_over_the_visible_surface_as_a_voxel_grid_would():
    """A scanner returns most points where the surface faces it; ``scan_density: even`` spreads
    them over what it sees by area (a dense real scan after register()'s voxel grid). On a unit
    sphere the share of returns seen at more than 60 degrees of incidence is then the share of
    the visible cap's area there, and the scanner's is far below it."""
    points = unit_sphere(32768, seed=5)
    camera = np.array([0.0, 0.0, 2.5])
    ray = (points - camera) / np.linalg.norm(points - camera, axis=1, keepdims=True)
    incidence = np.degrees(np.arccos(np.abs(np.einsum("ij,ij->i", ray, points))))
    cap = (incidence < 80.0) & (points[:, 2] > 0)  # the visible surface, within grazing_deg
    area_share = np.mean(incidence[cap] > 60)
    oblique = {}
    for density in ("scanner", "even"):
        p = ProtocolParams(num_points=2048, scan_noise=0.0, outlier_ratio=0.0, scan_density=density)
        view = scan_view(
            points, points, np.flatnonzero(cap), camera, 2048, np.random.default_rng(6), p
        )
        ray = (view - camera) / np.linalg.norm(view - camera, axis=1, keepdims=True)
        seen_at = np.degrees(np.arccos(np.abs(np.einsum("ij,ij->i", ray, view))))
        oblique[density] = np.mean(seen_at > 60)
    assert oblique["even"] == pytest.approx(area_share, abs=0.03)
    assert oblique["scanner"] < 0.7 * oblique["even"]
    with pytest.raises(ValueError, match="scan_density"):
        ProtocolParams(scan_density="lidar")
