"""Disk full: datagen and checkpointing on a real full filesystem (a small tmpfs, when this
process may mount one) and with an injected OSError; both fail clearly and keep the last good
state."""

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from rocnet.model import RoCNet, load_checkpoint, save_checkpoint
from tests.helpers import TINY
from tests.pipelines.test_train import TINY_MODEL, write_shards

# Slow: real processes killed and restarted (Ray workers, torchrun ranks, MLflow).
# `pytest -m 'not slow'` skips them for a quick loop.
pytestmark = pytest.mark.slow


@pytest.fixture
def small_disk(tmp_path):
    """A 1 MiB tmpfs (root only: CI runs as root); skipped where mounting is not allowed, the
    injected-fault tests below cover the same code paths."""
    mount = tmp_path / "disk"
    mount.mkdir()
    ok = (
        subprocess.run(
            ["mount", "-t", "tmpfs", "-o", "size=1m", "tmpfs", str(mount)], capture_output=True
        ).returncode
        == 0
    )
    if not ok:
        pytest.skip("cannot mount a tmpfs here (not root?)")
    yield mount
    subprocess.run(["umount", "-l", str(mount)], check=False)


def _no_temp_files(folder: Path) -> bool:
    return not [p for p in folder.rglob("*") if p.name.startswith(".") or p.suffix == ".tmp"]


def test_datagen_on_a_full_disk_fails_clearly_and_keeps_whole_shards(small_disk):
    out = small_disk / "shards"
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipelines.cli",
            "datagen",
            "--out",
            str(out),
            "source.count=24",
            "pairs_per_shape=4",
            "shard_size=8",
            "num_cpus=1",
        ],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert proc.returncode == 1, proc.stderr[-2000:]
    last = proc.stderr.strip().splitlines()[-1]
    assert "No space left on device" in last and "complete shards are kept" in last, last
    assert not (out / "manifest.json").exists()
    assert _no_temp_files(out)  # readers never see a partial shard
    import hashlib

    for record in out.glob("shard-*.tar.json"):  # every shard that is there is whole
        rec = json.loads(record.read_text())
        data = (out / rec["name"]).read_bytes()
        assert hashlib.sha256(data).hexdigest() == rec["sha256"]


def _train_config(tmp_path: Path, out_dir: Path) -> Path:
    write_shards(tmp_path / "train", [4, 4], seed=0)
    cfg = {
        "train_shards": str(tmp_path / "train"),
        "model": TINY_MODEL,
        "steps": 6,
        "warmup_steps": 1,
        "checkpoint_every": 2,
        "log_every": 2,
        "register": False,
        "out_dir": str(out_dir),
        "tracking_uri": f"sqlite:///{tmp_path / 'm.db'}",
    }
    path = tmp_path / "train.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def test_a_checkpoint_on_a_full_disk_fails_clearly_and_keeps_the_last_good_one(
    tmp_path, small_disk
):
    config = _train_config(tmp_path, small_disk / "run")
    script = Path(__file__).parents[2] / "pipelines" / "train.py"
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("MLFLOW_TRACKING_URI", None)
    proc = subprocess.run(
        [sys.executable, str(script), "--config", str(config)],
        capture_output=True,
        text=True,
        timeout=600,
        env=env,
    )
    assert proc.returncode == 1, proc.stderr[-3000:]
    last = proc.stderr.strip().splitlines()[-1]
    assert "cannot be written (No space left on device)" in last, last
    assert "last good checkpoint is kept" in last
    ckpt = small_disk / "run" / "checkpoints" / "last.pt"
    payload = load_checkpoint(ckpt)  # still whole, and loads safely
    assert 0 < payload["step"] < 6
    assert _no_temp_files(ckpt.parent)


def test_an_injected_write_error_keeps_the_previous_checkpoint(tmp_path, monkeypatch):
    path = tmp_path / "last.pt"
    model = RoCNet(TINY)
    save_checkpoint(path, model, step=1)
    real_fsync = os.fsync

    def disk_full(fd):
        raise OSError(28, "No space left on device")  # the flush of the new file fails

    monkeypatch.setattr(os, "fsync", disk_full)
    with pytest.raises(OSError, match="No space"):
        save_checkpoint(path, model, step=2)
    monkeypatch.setattr(os, "fsync", real_fsync)
    assert load_checkpoint(path)["step"] == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == ["last.pt"]
