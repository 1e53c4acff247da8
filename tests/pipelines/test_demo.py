"""The main job end to end through its real entry point (`rocnet demo`) with a tiny budget:
Ray datagen -> torchrun (2 gloo ranks) -> MLflow registry -> Ray evaluator -> report; then a
rerun that skips every finished stage."""

import json
import os
import subprocess
import sys
from pathlib import Path

import mlflow
import pytest

from pipelines.demo import DemoConfig
from rocnet.config import ModelConfig, load_config

# Slow: the whole job end to end: Ray datagen, torchrun, MLflow, the evaluator.
# `pytest -m 'not slow'` skips them for a quick loop.
pytestmark = pytest.mark.slow

TINY = [
    "train_data.source.count=6",
    "train_data.pairs_per_shape=2",
    "train_data.shard_size=4",
    "train_data.params.num_points=128",
    "train_data.params.partial_points=96",
    "val_data.source.count=2",
    "val_data.shard_size=2",
    "val_data.params.num_points=128",
    "val_data.params.partial_points=96",
    "test_data.source.count=3",
    "test_data.shard_size=2",
    "test_data.params.num_points=256",
    "test_data.params.partial_points=192",
    "train.model.dim=32",
    "train.model.layers=1",
    "train.model.dgcnn_channels=[32]",
    "train.model.dgcnn_k=8",
    "train.model.sinkhorn_iters=5",
    "train.steps=4",
    "train.warmup_steps=1",
    "train.val_every=2",
    "train.val_batches=2",
    "train.checkpoint_every=2",
    "evaluate.methods=[rocnet,icp]",
    "evaluate.figures=1",
]


def demo(workdir, cwd, *extra):
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    env.pop("MLFLOW_TRACKING_URI", None)
    return subprocess.run(
        [sys.executable, "-m", "pipelines.cli", "demo", "--workdir", str(workdir), *TINY, *extra],
        capture_output=True,
        text=True,
        timeout=900,
        env=env,
        cwd=cwd,
    )


def test_the_main_job_end_to_end_then_a_rerun_skips_every_stage(tmp_path):
    work, cwd = tmp_path / "work", tmp_path / "cwd"
    cwd.mkdir()
    first = demo(work, cwd)
    assert first.returncode == 0, (first.stdout + first.stderr)[-4000:]
    # Every stage's outputs, all under the work directory.
    for name in ("train", "val", "test"):
        manifest = json.loads((work / "shards" / name / "manifest.json").read_text())
        assert manifest["num_samples"] > 0
    assert (work / "checkpoints" / "last.pt").is_file()
    report = work / "report"
    assert "| method | RMSE(R)" in (report / "report.md").read_text()
    assert list((report / "figures").glob("cdf_*.png"))
    assert list((report / "figures").glob("registration_*.png"))
    assert list(cwd.iterdir()) == []  # nothing written outside the work directory
    mlflow.set_tracking_uri(f"sqlite:///{work / 'mlruns.db'}")
    client = mlflow.MlflowClient()
    version = client.get_model_version_by_alias("rocnet", "candidate")
    evals = client.search_runs(
        [client.get_experiment_by_name("rocnet-eval").experiment_id],
        f"tags.model_version = '{version.version}'",
    )
    assert len(evals) == 1 and evals[0].data.tags["model_name"] == "rocnet"
    # What it prints at the end.
    out = first.stdout
    assert "| rocnet |" in out and "| icp |" in out
    assert "promotion to @champion:" in out
    assert "mlflow ui --backend-store-uri sqlite:///" in out and "--host 127.0.0.1" in out
    assert "rocnet register a.ply b.ply --model models:/rocnet@" in out
    assert "report and pictures:" in out
    # A rerun skips every finished stage and registers nothing new.
    second = demo(work, cwd)
    assert second.returncode == 0, second.stderr[-3000:]
    assert second.stderr.count("complete, skipped") == 3
    assert "finished and registered as rocnet v1: skipped" in second.stderr
    assert "already evaluated: skipped" in second.stderr
    assert len(client.search_model_versions("name='rocnet'")) == 1
    assert len(client.search_runs([evals[0].info.experiment_id])) == 1


def test_the_main_job_rejects_an_unknown_key(tmp_path):
    out = demo(tmp_path, tmp_path, "train.stepz=3")
    assert out.returncode == 2 and "unknown key" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


@pytest.mark.parametrize(
    "name, protocol, epochs",
    [
        ("clean", "clean", 30),
        ("partial", "partial", 30),
        ("noisy", "partial_noise", 80),
    ],
)
def test_the_paper_configs_hold_the_papers_settings(name, protocol, epochs):
    """pipelines/configs/paper-*.yaml: the same job at the paper's settings (Tables 1-3)."""
    path = Path(__file__).parents[2] / "pipelines" / "configs" / f"paper-{name}.yaml"
    cfg = load_config(DemoConfig, path)
    assert cfg.train.model == ModelConfig()  # d = 96, L = 6, the paper's defaults
    assert (cfg.train.model.dim, cfg.train.model.layers) == (96, 6)
    assert cfg.train.lr == 1e-4 and cfg.evaluate.pose.top_k == 256
    assert cfg.train_data.protocols == {protocol: 1.0}
    assert cfg.train_data.pairs_per_shape * cfg.train.epochs == epochs
    assert cfg.train_data.source.kind == "modelnet_h5" and cfg.train_data.source.split == "train"
    assert cfg.test_data.source.split == "test"
