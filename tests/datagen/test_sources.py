"""Every source loads: official-layout fixtures written here, and the real ../shared/data."""

from pathlib import Path

import h5py
import numpy as np
import pytest
from scipy.spatial import cKDTree

from datagen.pairs import ProtocolParams, make_real_pair
from datagen.shards import real_pair
from datagen.sources import (
    load_bunny,
    load_folder,
    load_generated,
    load_modelnet_h5,
    load_modelnet_resampled,
    load_source,
    rotational_symmetry,
    unseen_categories,
)
from rocnet.geometry import apply_transform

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
    scans, _ = load_bunny(SHARED / "bunny")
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
    scans, _ = load_bunny(SHARED / "bunny")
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
