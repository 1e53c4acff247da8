from pathlib import Path

import numpy as np
import open3d as o3d
import pytest

from rocnet.io import read_points, write_points


@pytest.fixture
def cloud():
    return np.random.default_rng(0).normal(size=(300, 3))


@pytest.mark.parametrize("suffix", [".ply", ".pcd", ".xyz", ".npy"])
def test_point_formats_round_trip(tmp_path, cloud, suffix):
    path = tmp_path / f"c{suffix}"
    write_points(path, cloud)
    np.testing.assert_allclose(read_points(path), cloud, atol=1e-5)


def test_binary_ply_written_by_open3d(tmp_path, cloud):
    path = tmp_path / "b.ply"
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud))
    assert o3d.io.write_point_cloud(str(path), pcd, write_ascii=False)
    np.testing.assert_allclose(read_points(path), cloud)


def test_txt_with_commas_and_normals_like_modelnet(tmp_path, cloud):
    path = tmp_path / "airplane_0001.txt"
    normals = np.tile([0.0, 0.0, 1.0], (len(cloud), 1))
    path.write_text("\n".join(",".join(f"{v:.6f}" for v in r) for r in np.c_[cloud, normals]))
    np.testing.assert_allclose(read_points(path), cloud, atol=1e-6)


def test_txt_with_whitespace(tmp_path, cloud):
    path = tmp_path / "c.txt"
    np.savetxt(path, cloud)
    np.testing.assert_allclose(read_points(path), cloud)


def cube_off(header="OFF\n8 6 0\n"):
    v = [(x, y, z) for x in (0, 1) for y in (0, 1) for z in (0, 1)]
    quads = [(0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3)]
    return (
        header
        + "".join(f"{a} {b} {c}\n" for a, b, c in v)
        + "".join("4 " + " ".join(map(str, q)) + "\n" for q in quads)
    )


@pytest.mark.parametrize("header", ["OFF\n8 6 0\n", "OFF8 6 0\n"])  # the second is ModelNet's bug
def test_off_mesh_is_sampled_on_its_surface(tmp_path, header):
    path = tmp_path / "cube.off"
    path.write_text(cube_off(header))
    pts = read_points(path)
    assert pts.shape == (10_000, 3)
    # Every sample lies on a face of the unit cube.
    on_face = np.isclose(pts, 0, atol=1e-9) | np.isclose(pts, 1, atol=1e-9)
    assert on_face.any(axis=1).all()
    assert pts.min() >= -1e-9 and pts.max() <= 1 + 1e-9


def test_bad_files_name_the_file(tmp_path, cloud):
    cases = {}
    cases["missing.ply"] = None
    cases["empty.ply"] = b""
    cases["noise.ply"] = np.random.default_rng(1).bytes(2000)
    cases["noise.pcd"] = np.random.default_rng(2).bytes(2000)
    cases["noise.off"] = np.random.default_rng(3).bytes(2000)
    cases["noise.npy"] = np.random.default_rng(4).bytes(2000)
    cases["words.txt"] = b"hello world\nfoo bar baz\n"
    cases["two_cols.txt"] = b"1 2\n3 4\n5 6\n"
    cases["shape.unknown"] = b"1 2 3\n"
    cases["trunc.off"] = cube_off().encode()[:60]
    cases["badface.off"] = cube_off().replace("4 0 1 3 2", "4 0 1 3 99").encode()
    for name, data in cases.items():
        path = tmp_path / name
        if data is not None:
            path.write_bytes(data)
        with pytest.raises(ValueError) as e:
            read_points(path)
        assert name in str(e.value), (name, str(e.value))


@pytest.mark.parametrize("ascii_", [True, False])
def test_truncated_ply_is_refused(tmp_path, cloud, ascii_):
    full = tmp_path / "full.ply"
    pcd = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(cloud))
    o3d.io.write_point_cloud(str(full), pcd, write_ascii=ascii_)
    cut = tmp_path / "cut.ply"
    raw = full.read_bytes()
    cut.write_bytes(raw[: len(raw) // 2])
    with pytest.raises(ValueError, match="cut.ply"):
        read_points(cut)


def test_pickled_npy_is_refused(tmp_path):
    path = tmp_path / "obj.npy"
    np.save(path, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(ValueError, match="obj.npy"):
        read_points(path)


def test_nan_in_a_file_is_reported_with_the_file(tmp_path, cloud):
    cloud[3] = np.nan
    path = tmp_path / "nan.npy"
    np.save(path, cloud)
    with pytest.raises(ValueError, match=r"nan.npy.*NaN"):
        read_points(path)


SHARED = Path(__file__).resolve().parents[3] / "shared" / "data"


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/data is not beside the checkout")
def test_real_files_read():
    """The Stanford Bunny range scan (ASCII PLY with an extra range_grid element) and a
    ModelNet40 resampled shape (comma-separated x,y,z,nx,ny,nz)."""
    bunny = read_points(SHARED / "bunny" / "bun000.ply")
    assert bunny.shape == (40_256, 3) and np.ptp(bunny, axis=0).max() < 0.3  # metres
    shape = next((SHARED / "modelnet40_normal_resampled_subset" / "airplane").glob("*.txt"))
    pts = read_points(shape)
    assert pts.shape == (10_000, 3) and np.linalg.norm(pts, axis=1).max() <= 1.0 + 1e-6
