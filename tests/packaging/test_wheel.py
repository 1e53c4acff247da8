"""The built wheel, as a user installs it: in a fresh virtual environment outside the repository,
first light (``pip install rocnet``), then with the pipeline extra."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from datagen.pairs import ProtocolParams, make_pair
from datagen.shapes import make_shape
from rocnet.io import write_points

ROOT = Path(__file__).resolve().parents[2]
EXTRA_ONLY = ("ray", "mlflow", "webdataset", "h5py", "matplotlib")

pytestmark = pytest.mark.slow


def run(cmd, cwd, timeout=900, **kw):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "VIRTUAL_ENV")}
    env |= {"RAY_USAGE_STATS_ENABLED": "0", "MLFLOW_DISABLE_TELEMETRY": "true"}
    return subprocess.run(
        [str(c) for c in cmd],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=timeout,
        **kw,
    )


@pytest.fixture(scope="module")
def wheel(tmp_path_factory) -> Path:
    """The wheel of the committed tree plus the working changes, built from a copy (the build
    writes nothing into the checkout)."""
    tmp = tmp_path_factory.mktemp("wheel")
    files = run(["git", "ls-files", "-co", "--exclude-standard"], ROOT).stdout.split()
    src = tmp / "src"
    for name in files:
        if (ROOT / name).is_file():
            (src / name).parent.mkdir(parents=True, exist_ok=True)
            (src / name).write_bytes((ROOT / name).read_bytes())
    built = run(
        [
            sys.executable,
            "-m",
            "pip",
            "wheel",
            "--no-deps",
            "--no-build-isolation",
            "-w",
            tmp / "dist",
            src,
        ],
        tmp,
    )
    assert built.returncode == 0, built.stderr[-2000:]
    (found,) = (tmp / "dist").glob("rocnet-*.whl")
    return found


def test_the_light_install_registers_and_the_extra_runs_datagen(wheel, tmp_path):
    venv = tmp_path / "venv"
    assert run([sys.executable, "-m", "venv", venv], tmp_path).returncode == 0
    python, rocnet = venv / "bin" / "python", venv / "bin" / "rocnet"
    # --no-compile: the byte-code of what is imported is written on first import instead.
    pip = [python, "-m", "pip", "install", "-q", "--no-compile", "-c", ROOT / "constraints.txt"]

    # pip install rocnet: what register() needs, and nothing of the pipeline extra.
    light = run([*pip, wheel], tmp_path)
    assert light.returncode == 0, light.stderr[-2000:]
    names = run([python, "-m", "pip", "list", "--format=json"], tmp_path).stdout
    installed = {p["name"].lower() for p in json.loads(names)}
    assert not installed & set(EXTRA_ONLY), installed & set(EXTRA_ONLY)
    pair = make_pair(
        make_shape(3, 0).points,
        "partial",
        np.random.default_rng(0),
        ProtocolParams(num_points=512, partial_points=384),
    )
    write_points(tmp_path / "a.ply", pair.src)
    write_points(tmp_path / "b.ply", pair.tgt)
    reg = run([rocnet, "register", "a.ply", "b.ply", "--json"], tmp_path)
    assert reg.returncode in (0, 1), reg.stderr[-2000:]  # 1: ran, no reliable pose
    assert np.asarray(json.loads(reg.stdout)["transform"]).shape == (4, 4)
    # A pipeline command says, in one line, what is missing.
    gen = run([rocnet, "datagen", "--out", "shards"], tmp_path)
    assert gen.returncode == 1
    assert gen.stderr.strip().count("\n") == 0, gen.stderr
    assert "rocnet[pipeline]" in gen.stderr and "datagen" in gen.stderr

    # pip install 'rocnet[pipeline]': the shipped datagen config runs (a small override of it).
    full = run([*pip, f"{wheel}[pipeline]"], tmp_path)
    assert full.returncode == 0, full.stderr[-2000:]
    gen = run(
        [
            rocnet,
            "datagen",
            "--out",
            "shards",
            "source.count=2",
            "pairs_per_shape=2",
            "shard_size=2",
            "num_cpus=1",
        ],
        tmp_path,
    )
    assert gen.returncode == 0, gen.stderr[-2000:]
    manifest = json.loads((tmp_path / "shards" / "manifest.json").read_text())
    assert manifest["num_samples"] == 4 and len(list((tmp_path / "shards").glob("*.tar"))) == 2
