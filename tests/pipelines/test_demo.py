"""The demo through its real entry point (`rocnet demo`), with a tiny budget."""

import subprocess
import sys

import numpy as np

from rocnet import RoCNet


def test_demo_trains_saves_and_prints_both_transforms(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "rocnet.cli", "demo", "--workdir", str(tmp_path), "steps=3",
         "model.dim=32", "model.layers=1", "model.dgcnn_channels=[32]", "model.sinkhorn_iters=5",
         "test_pairs=2"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 0, out.stderr
    assert "True transform" in out.stdout and "Recovered transform" in out.stdout
    assert "Rotation error" in out.stdout
    assert "| RoCNet + RANSAC + ICP |" in out.stdout and "On 2 unseen" in out.stdout
    model = RoCNet.from_checkpoint(tmp_path / "demo.pt")
    assert model.config.dim == 32 and model.config.layers == 1
    # The printed true transform is a rigid 4x4.
    lines = out.stdout.split("True transform:")[1].split("Recovered")[0]
    t = np.array([float(v) for v in lines.replace("[", " ").replace("]", " ").split()])
    assert t.shape == (16,) and np.allclose(t[12:], [0, 0, 0, 1])


def test_demo_rejects_an_unknown_key(tmp_path):
    out = subprocess.run(
        [sys.executable, "-m", "rocnet.cli", "demo", "--workdir", str(tmp_path), "stepz=3"],
        capture_output=True, text=True, timeout=300,
    )  # fmt: skip
    assert out.returncode == 2 and "unknown key" in out.stderr
