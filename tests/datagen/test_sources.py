"""Every source loads: official-layout fixtures written here, and the real ../shared/data."""

from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.spatial import cKDTree

from datagen.pairs import ProtocolParams, make_pair, make_real_pair
from datagen.shards import real_pair
from datagen.sources import (
    load_folder,
    load_generated,
    load_modelnet_h5,
    load_modelnet_resampled,
    load_scans,
    load_source,
    rotational_symmetry,
    unseen_categories,
)
from rocnet.geometry import apply_transform
from tests.helpers import write_scan_set

SHARED = Path(__file__).resolve().parents[3] / "shared" / "data"
needs_shared = pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/data is absent")


def write_h5_layout(folder: Path, files: int = 3, per_file: int = 4) -> None:
    """The official modelnet40_ply_hdf5_2048 layout, with several h5 files."""
    folder.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(0)
    (folder / "shape_names.txt").write_text("\n".join(f"class{i}" for i in range(40)) + "\n")
    names = []
    for f in range(files):
        name = f"ply_data_train{f}.h5"
        names.append(f"data/modelnet40_ply_hdf5_2048/{name}")
        with h5py.File(folder / name, "w") as h:
            h["data"] = rng.normal(size=(per_file, 2048, 3)).astype(np.float32)
            h["label"] = rng.integers(0, 40, size=(per_file, 1)).astype(np.uint8)
    (folder / "train_files.txt").write_text("\n".join(names) + "\n")


def test_modelnet_h5_official_layout_with_many_files(tmp_path):
    write_h5_layout(tmp_path, files=3, per_file=4)
    shapes, skipped = load_modelnet_h5(tmp_path, "train")
    assert len(shapes) == 12 and not skipped
    assert all(s.points.shape == (1024, 3) for s in shapes)  # the first 1,024 points
    with h5py.File(tmp_path / "ply_data_train1.h5") as h:
        np.testing.assert_array_equal(shapes[4].points, h["data"][0, :1024])
        assert shapes[4].label == int(h["label"][0, 0])


def test_a_corrupt_h5_is_skipped_with_its_reason(tmp_path):
    write_h5_layout(tmp_path, files=2)
    (tmp_path / "ply_data_train1.h5").write_bytes(b"garbage")
    shapes, skipped = load_modelnet_h5(tmp_path, "train")
    assert len(shapes) == 4 and skipped[0][0] == "ply_data_train1.h5"


@needs_shared
def test_shared_modelnet_subsets_load():
    train, _ = load_modelnet_h5(SHARED / "modelnet40_ply_hdf5_2048_subset", "train")
    test, _ = load_modelnet_h5(SHARED / "modelnet40_ply_hdf5_2048_subset", "test")
    assert (len(train), len(test)) == (127, 29)
    res, skipped = load_modelnet_resampled(SHARED / "modelnet40_normal_resampled_subset", "test")
    assert len(res) == 29 and not skipped and res[0].points.shape == (10_000, 3)
    assert {s.name for s in res} == {s.name for s in test}  # the same shapes in both layouts
    unseen = unseen_categories(train, "test")
    assert unseen and all(20 <= s.label < 40 for s in unseen)


def test_user_folder_with_a_bad_file(tmp_path):
    (tmp_path / "chairs").mkdir()
    np.save(tmp_path / "chairs" / "a.npy", np.random.default_rng(0).normal(size=(500, 3)))
    np.savetxt(tmp_path / "chairs" / "b.txt", np.random.default_rng(1).normal(size=(500, 3)))
    (tmp_path / "broken.ply").write_bytes(b"not a ply")
    shapes, skipped = load_folder(tmp_path)
    assert sorted(s.name for s in shapes) == ["chairs/a.npy", "chairs/b.txt"]
    assert skipped[0][0] == "broken.ply" and "PLY" in skipped[0][1]


def test_a_folder_scan_in_millimetres_gives_the_pairs_of_its_unit_sphere_twin(tmp_path):
    # The synthetic protocols' noise, poses and ground-truth radius are in unit-sphere units;
    # a user's scan in millimetres, far from the origin, must give the same pairs as its twin.
    rng = np.random.default_rng(0)
    unit = rng.normal(size=(3000, 3)) * [1.0, 0.6, 0.3]
    unit = (unit - unit.mean(0)) / np.linalg.norm(unit - unit.mean(0), axis=1).max()
    (tmp_path / "mm").mkdir()
    (tmp_path / "unit").mkdir()
    np.save(tmp_path / "mm" / "scan.npy", unit * 250.0 + [4000.0, -1200.0, 800.0])
    np.save(tmp_path / "unit" / "scan.npy", unit)
    (mm,), _ = load_folder(tmp_path / "mm")
    (twin,), _ = load_folder(tmp_path / "unit")
    assert np.abs(mm.points.mean(0)).max() < 1e-5
    assert np.linalg.norm(mm.points, axis=1).max() == pytest.approx(1.0, abs=1e-5)
    np.testing.assert_allclose(mm.points, twin.points, atol=1e-5)
    for protocol in ("low_overlap_independent", "partial_noise"):
        a = make_pair(mm.points, protocol, np.random.default_rng(1))
        b = make_pair(twin.points, protocol, np.random.default_rng(1))
        assert len(a.corr) > 100 and len(a.corr) == len(b.corr)
        np.testing.assert_allclose(a.src, b.src, atol=1e-4)


def test_generated_shapes_are_deterministic_and_symmetric_ones_are_tagged():
    a, _ = load_generated(24, seed=3)
    b, _ = load_generated(24, seed=3)
    assert [s.name for s in a] == [s.name for s in b]
    np.testing.assert_array_equal(a[5].points, b[5].points)
    assert len({s.category for s in a}) == 24
    assert sum("symmetric" in s.tags for s in a) <= 3  # rare
    ring = np.random.default_rng(0).normal(size=(2000, 3))
    sphere = ring / np.linalg.norm(ring, axis=1, keepdims=True)
    assert rotational_symmetry(sphere, tol=0.1)
    assert not rotational_symmetry(a[0].points[:1024] * [1.0, 0.5, 0.25] + [0.3, 0, 0], tol=0.01)


def test_unknown_source_and_missing_path_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="unknown kind"):
        load_source("shapenet", str(tmp_path))
    with pytest.raises(ValueError, match="does not exist"):
        load_source("modelnet_h5", str(tmp_path / "nope"))


@needs_shared
def test_bunny_scans_agree_after_alignment():
    scans, _ = load_scans(SHARED / "bunny")
    a, b = {s.name: s for s in scans}["bun000"], {s.name: s for s in scans}["bun045"]
    world_a, world_b = apply_transform(a.points, a.pose), apply_transform(b.points, b.pose)
    d, _ = cKDTree(world_b).query(world_a)
    assert np.median(d) < 1e-3  # metres
    pair = make_real_pair(a.points, a.pose, b.points, b.pose, np.random.default_rng(0))
    moved = apply_transform(pair.src[pair.corr[:, 0]], pair.transform)
    assert len(pair.corr) > 100
    assert (
        np.linalg.norm(moved - pair.tgt[pair.corr[:, 1]], axis=1).max() <= pair.meta["match_radius"]
    )


@needs_shared
def test_real_scan_pairs_turn_further_with_turn_deg_and_keep_their_matches():
    scans, _ = load_scans(SHARED / "bunny")
    shapes = [s for s in scans if s.name in ("bun000", "bun045")]
    plain = real_pair(shapes, 0, np.random.default_rng(3), ProtocolParams(num_points=1024))
    turned = real_pair(
        shapes, 0, np.random.default_rng(3), ProtocolParams(num_points=1024, turn_deg=90.0)
    )
    np.testing.assert_array_equal(plain.src, turned.src)  # the same pair, then turned
    np.testing.assert_array_equal(plain.corr, turned.corr)
    assert turned.meta["turn_deg"] == 90.0
    moved = apply_transform(turned.src[turned.corr[:, 0]], turned.transform)
    gap = np.linalg.norm(moved - turned.tgt[turned.corr[:, 1]], axis=1)
    assert gap.max() <= turned.meta["match_radius"] * (1 + 1e-6)
    assert not np.allclose(plain.transform, turned.transform, atol=1e-3)


def test_scans_of_any_object_load_from_their_stanford_conf(tmp_path):
    poses = write_scan_set(tmp_path / "thing")
    for where in (tmp_path / "thing", tmp_path / "thing" / "thing.conf"):
        scans, skipped = load_source("scans", str(where))
        assert [s.name for s in scans] == ["view0", "view1", "view2"] and not skipped
        for scan, pose in zip(scans, poses, strict=True):
            np.testing.assert_allclose(scan.pose, pose, atol=1e-6)
    world = [apply_transform(s.points, s.pose) for s in scans]
    d, _ = cKDTree(world[1]).query(world[0])
    assert np.median(d) < 1e-4  # the two near views coincide where they overlap


def test_scan_sets_without_one_good_conf_are_refused_by_name(tmp_path):
    write_scan_set(tmp_path / "two")
    (tmp_path / "two" / "other.conf").write_text("bmesh view0.ply 0 0 0 0 0 0 1\n")
    with pytest.raises(ValueError, match=r"2 \.conf files \(other.conf, thing.conf\)"):
        load_scans(tmp_path / "two")
    (tmp_path / "none").mkdir()
    with pytest.raises(ValueError, match="none: scans need one alignment file.*found no"):
        load_scans(tmp_path / "none")
    (tmp_path / "two" / "other.conf").write_text("bmesh view0.ply 0 0 0 0 0 1\n")
    with pytest.raises(ValueError, match=r"other.conf: line 1: bad bmesh line \(6 numbers, not 7"):
        load_scans(tmp_path / "two" / "other.conf")


def test_real_pairs_are_made_only_of_scans_that_overlap(tmp_path):
    """Views 40 degrees apart share most of what they see; the view opposite shares little.
    Each scan is paired with one that shares at least min_overlap, never the opposite view."""
    write_scan_set(tmp_path / "thing")
    scans, _ = load_scans(tmp_path / "thing")
    params = ProtocolParams(num_points=512)
    partners = set()
    for i in range(8):
        pair = real_pair(scans, 0, np.random.default_rng(i), params)
        partners.add(pair.meta["partner"])
        assert pair.meta["overlap"] >= params.min_overlap
        moved = apply_transform(pair.src[pair.corr[:, 0]], pair.transform)
        gap = np.linalg.norm(moved - pair.tgt[pair.corr[:, 1]], axis=1)
        assert len(pair.corr) > 50 and gap.max() <= pair.meta["match_radius"] * (1 + 1e-6)
    assert partners == {"view1"}
    with pytest.raises(ValueError, match="scan view2: no other scan shares"):
        real_pair(scans, 2, np.random.default_rng(0), params)
    loose = ProtocolParams(num_points=512, min_overlap=0.0)
    partners = {
        real_pair(scans, 0, np.random.default_rng(i), loose).meta["partner"] for i in range(16)
    }
    assert partners == {"view1", "view2"}  # drawn among all that share enough


def test_real_low_overlap_cuts_each_scan_by_its_own_plane(tmp_path):
    write_scan_set(tmp_path / "thing")
    scans, _ = load_scans(tmp_path / "thing")
    params = ProtocolParams(num_points=512)
    whole = real_pair(scans, 0, np.random.default_rng(3), params)
    cut = real_pair(scans, 0, np.random.default_rng(3), params, "real_low_overlap")
    assert cut.protocol == cut.meta["protocol"] == "real_low_overlap"
    assert len(cut.src) == len(cut.tgt) == round(params.keep_ratio * 512)
    assert cut.meta["kept_overlap"] < whole.meta["overlap"] == cut.meta["overlap"]
    assert len(cut.corr) < len(whole.corr)
    moved = apply_transform(cut.src[cut.corr[:, 0]], cut.transform)
    gap = np.linalg.norm(moved - cut.tgt[cut.corr[:, 1]], axis=1)
    assert gap.max() <= cut.meta["match_radius"] * (1 + 1e-6)
    np.testing.assert_allclose(cut.transform, whole.transform)  # the same pair, then cut


def test_real_pairs_made_with_a_kept_overlaps_table_are_the_same_pairs(tmp_path):
    """The evaluator and datagen keep the scan pairs' overlaps across the pairs they make;
    the pairs are those made without it, and each scan pair is measured once."""
    write_scan_set(tmp_path / "thing")
    scans, _ = load_scans(tmp_path / "thing")
    params, overlaps = ProtocolParams(num_points=256), {}
    for i in range(4):
        kept = real_pair(scans, i % 2, np.random.default_rng(i), params, overlaps=overlaps)
        fresh = real_pair(scans, i % 2, np.random.default_rng(i), params)
        np.testing.assert_array_equal(kept.src, fresh.src)
        np.testing.assert_array_equal(kept.tgt, fresh.tgt)
        assert kept.meta == fresh.meta
    assert sorted(overlaps) == [(0, 1), (0, 2), (1, 0), (1, 2)]
