"""The command line, run as a user runs it: a separate process, real files."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from rocnet.geometry import rotation_angle_deg
from rocnet.io import write_points
from rocnet.model import save_checkpoint


def rocnet(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "pipelines.cli", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


@pytest.fixture(scope="module")
def files(overfit, tmp_path_factory):
    d = tmp_path_factory.mktemp("cli")
    write_points(d / "src.ply", overfit.pair.src)
    np.save(d / "tgt.npy", overfit.pair.tgt)
    save_checkpoint(d / "model.pt", overfit.model)
    return d


def test_help_lists_every_subcommand():
    out = rocnet("--help")
    assert out.returncode == 0
    assert "register" in out.stdout and "demo" in out.stdout


def test_register_prints_the_transform(files, overfit):
    out = rocnet("register", files / "src.ply", files / "tgt.npy", "--model", files / "model.pt")
    assert out.returncode == 0, out.stderr
    t = np.array([[float(v) for v in line.split()] for line in out.stdout.strip().splitlines()])
    assert t.shape == (4, 4)
    assert rotation_angle_deg(overfit.pair.transform[:3, :3].T @ t[:3, :3]) < 1.0


def test_register_json_and_aligned_output(files, overfit):
    out = rocnet(
        "register",
        files / "src.ply",
        files / "tgt.npy",
        "--model",
        files / "model.pt",
        "--json",
        "--out",
        files / "aligned.ply",
        "icp=true",
    )
    assert out.returncode == 0, out.stderr
    result = json.loads(out.stdout)
    assert np.array(result["transform"]).shape == (4, 4) and result["success"]
    assert result["num_matches"] == len(result["matches"]) > 0
    from rocnet.io import read_points

    aligned = read_points(files / "aligned.ply")
    truth = overfit.pair.src @ overfit.pair.transform[:3, :3].T + overfit.pair.transform[:3, 3]
    assert np.median(np.linalg.norm(aligned - truth, axis=1)) < 0.01


@pytest.mark.parametrize(
    "make, message",
    [
        (lambda d: d / "nope.ply", "file not found"),
        (lambda d: (d / "x.abc").write_text("1 2 3") and d / "x.abc", "unknown file type"),
        (lambda d: (d / "n.ply").write_bytes(b"ply\nformat ascii 1.0\n") and d / "n.ply", "header"),
        (lambda d: np.save(d / "few.npy", np.eye(4)[:, :3]) or d / "few.npy", "at least"),
    ],
)
def test_bad_input_exits_2_with_one_line(files, make, message):
    bad = make(files)
    out = rocnet("register", bad, files / "tgt.npy", "--model", files / "model.pt")
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and message in lines[0] and str(bad) in lines[0], out.stderr


def test_missing_model_file_and_bad_override_exit_2(files):
    out = rocnet("register", files / "src.ply", files / "tgt.npy", "--model", files / "nope.pt")
    assert out.returncode == 2 and "nope.pt" in out.stderr
    out = rocnet(
        "register", files / "src.ply", files / "tgt.npy", "--model", files / "model.pt", "icpp=1"
    )
    assert out.returncode == 2 and "unknown key" in out.stderr


def test_version_and_a_help_that_lists_every_setting_with_its_default():
    import dataclasses
    from importlib.metadata import version

    from rocnet.config import PoseConfig

    out = rocnet("--version")
    assert out.returncode == 0
    assert out.stdout.strip() == f"rocnet {version('rocnet')}"
    out = rocnet("register", "--help")
    assert out.returncode == 0
    for f in dataclasses.fields(PoseConfig):
        assert f"  {f.name}=" in out.stdout, f.name
    assert "  top_k=256\n" in out.stdout and "  icp=false\n" in out.stdout
    assert "exit status" in rocnet("--help").stdout


def test_a_setting_copied_from_the_help_is_accepted(files):
    """refine=[0.6,0.4] as --help prints it parses back to the default."""
    out = rocnet(
        "register",
        files / "src.ply",
        files / "tgt.npy",
        "--model",
        files / "model.pt",
        "--json",
        "refine=[0.6,0.4]",
        "icp=false",
    )
    assert out.returncode in (0, 1), out.stderr
    assert "transform" in json.loads(out.stdout)


def test_device_choice(files):
    """--device cpu runs; auto falls back to the CPU here; cuda without a GPU: one line, exit 2."""
    import torch

    base = ["register", files / "src.ply", files / "tgt.npy", "--model", files / "model.pt"]
    for device in ("cpu", "auto"):
        out = rocnet(*base, "--device", device, "--json")
        assert out.returncode in (0, 1), out.stderr
    if torch.cuda.is_available():
        return  # the refusal below is for machines without CUDA
    out = rocnet(*base, "--device", "cuda")
    assert out.returncode == 2
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "CUDA" in lines[0], out.stderr


def test_a_batch_reports_a_broken_file_goes_on_and_a_rerun_skips_what_is_done(files, tmp_path):
    (tmp_path / "broken.ply").write_text(
        "ply\nformat ascii 1.0\nelement vertex 9\nend_header\n1 2\n"
    )
    csv_path = tmp_path / "pairs.csv"
    csv_path.write_text(
        f"src,tgt\n{files}/src.ply,{files}/tgt.npy\nbroken.ply,{files}/tgt.npy\n"
        f"{files}/src.ply,{files}/src.ply\n"
    )
    out_dir = tmp_path / "out"
    model = ["--model", files / "model.pt"]
    first = rocnet("register", "--pairs", csv_path, "--out-dir", out_dir, *model)
    assert first.returncode == 1, first.stderr  # one pair could not be read
    rows = [json.loads(line) for line in first.stdout.splitlines()]
    assert len(rows) == 3
    assert [("error" in r) for r in rows] == [False, True, False]
    assert "broken.ply" in rows[1]["error"] and "transform" in rows[0]
    assert "3 pairs: 2 registered, 0 without a reliable pose, 1 unreadable" in first.stderr
    saved = (out_dir / "results.jsonl").read_text().splitlines()
    assert [json.loads(line) for line in saved] == rows
    second = rocnet("register", "--pairs", csv_path, "--out-dir", out_dir, *model)
    again = [json.loads(line) for line in second.stdout.splitlines()]
    assert len(again) == 1 and "broken.ply" in again[0]["src"]  # only the unreadable one
    assert "2 already done" in second.stderr


def test_a_folder_registers_each_scan_onto_the_one_before(files, tmp_path):
    import shutil

    scans = tmp_path / "scans"
    scans.mkdir()
    for i in range(3):
        shutil.copy(files / "src.ply", scans / f"scan_{i:02d}.ply")
    out = rocnet(
        "register", "--folder", scans, "--out-dir", tmp_path / "out", "--model", files / "model.pt"
    )
    rows = [json.loads(line) for line in out.stdout.splitlines()]
    assert [(Path(r["src"]).name, Path(r["tgt"]).name) for r in rows] == [
        ("scan_01.ply", "scan_00.ply"),
        ("scan_02.ply", "scan_01.ply"),
    ]
    for r in rows:  # identical scans: the identity
        assert rotation_angle_deg(np.asarray(r["transform"])[:3, :3]) < 1.0


def test_register_wants_a_pair_or_a_batch(files):
    out = rocnet("register", files / "src.ply")
    assert out.returncode == 2 and "give SRC and TGT" in out.stderr


def test_viz_writes_a_picture_that_opens(files, tmp_path):
    import matplotlib.image

    out = rocnet(
        "register",
        files / "src.ply",
        files / "tgt.npy",
        "--model",
        files / "model.pt",
        "--viz",
        tmp_path / "result.png",
    )
    assert out.returncode in (0, 1), out.stderr
    image = matplotlib.image.imread(tmp_path / "result.png")
    assert image.shape[0] > 300 and image.shape[1] > 900
    assert image[..., :3].std() > 0.05  # not a blank canvas


def test_out_keeps_the_source_files_colours_and_moves_its_normals(files, tmp_path):
    import open3d as o3d

    src = o3d.io.read_point_cloud(str(files / "src.ply"))
    src.estimate_normals()
    src.colors = o3d.utility.Vector3dVector(np.random.default_rng(0).random((len(src.points), 3)))
    o3d.io.write_point_cloud(str(tmp_path / "src.ply"), src)
    out = rocnet(
        "register",
        tmp_path / "src.ply",
        files / "tgt.npy",
        "--model",
        files / "model.pt",
        "--json",
        "--out",
        tmp_path / "moved.ply",
    )
    assert out.returncode in (0, 1), out.stderr
    t = np.asarray(json.loads(out.stdout)["transform"])
    moved = o3d.io.read_point_cloud(str(tmp_path / "moved.ply"))
    np.testing.assert_allclose(np.asarray(moved.colors), np.asarray(src.colors), atol=1 / 255)
    np.testing.assert_allclose(
        np.asarray(moved.points), np.asarray(src.points) @ t[:3, :3].T + t[:3, 3], atol=1e-5
    )
    np.testing.assert_allclose(
        np.asarray(moved.normals), np.asarray(src.normals) @ t[:3, :3].T, atol=1e-5
    )
