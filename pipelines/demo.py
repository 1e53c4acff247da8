"""The main job: the whole pipeline on the embedded default, under one work directory.

    rocnet demo [--config pipelines/configs/demo.yaml] [--workdir runs/demo] [k=v]

1. datagen: a Ray job writes train, validation and test shards of generated shapes;
2. train: torchrun with ``nproc`` processes trains on them (DDP), tracked in MLflow, and
   registers the model as ``models:/<name>@candidate``;
3. evaluate: Ray actors score the candidate against the classical methods on the test shards,
   promote it to ``@champion`` if it wins, and write the report.

Everything goes under ``--workdir`` (shards/, checkpoints/, report/, mlruns.db with its
artifacts); deleting it starts from scratch. A rerun skips finished stages (the shards in a
manifest with the same config hash, a finished and registered training run, an evaluation of
that version) and a killed run resumes inside the stage it was in. ``RAY_ADDRESS`` and
``MLFLOW_TRACKING_URI`` point the same job at a cluster and a tracking server.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import mlflow
import torch
import yaml

from pipelines.datagen import DatagenConfig
from pipelines.datagen import run as run_datagen
from pipelines.evaluate import EvalConfig, evaluate, summary_table
from pipelines.ray_cluster import ray_session
from pipelines.train import TrainConfig, run_torchrun, torchrun_command
from rocnet.config import config_hash, config_to_dict, load_config
from rocnet.io import atomic_write

DEFAULT_CONFIG = Path(__file__).parent / "configs" / "demo.yaml"


@dataclass(frozen=True)
class DemoConfig:
    """Three datagen jobs, one training run and one evaluation. Their output paths and the
    tracking URI are set from the work directory; the rest is as in each stage's own config."""

    train_data: DatagenConfig = field(default_factory=DatagenConfig)
    val_data: DatagenConfig = field(default_factory=DatagenConfig)
    test_data: DatagenConfig = field(default_factory=DatagenConfig)
    train: TrainConfig = field(default_factory=TrainConfig)
    evaluate: EvalConfig = field(default_factory=EvalConfig)
    nproc: int = 2  # torchrun processes


@dataclass(frozen=True)
class Layout:
    """Where each stage writes, under the work directory."""

    root: Path

    @property
    def shards(self) -> Path:
        return self.root / "shards"

    @property
    def tracking_uri(self) -> str:
        return os.environ.get("MLFLOW_TRACKING_URI") or f"sqlite:///{self.root / 'mlruns.db'}"

    @property
    def stages(self) -> Path:
        return self.root / "stages.json"


def resolve(cfg: DemoConfig, layout: Layout) -> DemoConfig:
    """Point every stage at the work directory."""
    shards = layout.shards
    data = {
        name: dataclasses.replace(getattr(cfg, name), out=str(shards / name.split("_")[0]))
        for name in ("train_data", "val_data", "test_data")
    }
    train = dataclasses.replace(
        cfg.train,
        train_shards=str(shards / "train"),
        val_shards=str(shards / "val"),
        out_dir=str(layout.root),
        tracking_uri=layout.tracking_uri,
    )
    evaluate = dataclasses.replace(
        cfg.evaluate,
        model=f"models:/{cfg.train.model_name}@candidate",
        data=str(shards / "test"),
        out=str(layout.root / "report"),
        cache=str(layout.root / "cache"),
        tracking_uri=layout.tracking_uri,
    )
    return dataclasses.replace(cfg, **data, train=train, evaluate=evaluate)


def _read_stages(layout: Layout) -> dict:
    return json.loads(layout.stages.read_text()) if layout.stages.is_file() else {}


def _write_stages(layout: Layout, stages: dict) -> None:
    with atomic_write(layout.stages) as f:
        f.write(json.dumps(stages, indent=2, sort_keys=True).encode())


def _banner(n: int, text: str) -> None:
    print(f"\n== {n}/3 {text}", file=sys.stderr, flush=True)


def stage_datagen(cfg: DemoConfig, layout: Layout, stages: dict) -> None:
    """The three shard sets on one Ray (local unless RAY_ADDRESS); a set whose manifest has
    this config's hash is complete and skipped, a partial one resumes."""
    todo = []
    for name in ("train_data", "val_data", "test_data"):
        dcfg = getattr(cfg, name)
        manifest = Path(dcfg.out) / "manifest.json"
        done = manifest.is_file() and json.loads(manifest.read_text())["config_hash"] == (
            config_hash(dcfg)
        )
        print(f"   {name}: {'complete, skipped' if done else 'generating'}", file=sys.stderr)
        if not done:
            todo.append(dcfg)
    if not todo:
        return
    with ray_session(cfg.nproc):  # one Ray for the three sets
        for dcfg in todo:
            m = run_datagen(dcfg)
            print(
                f"   {m['num_samples']} pairs in {len(m['shards'])} shards at {dcfg.out}",
                file=sys.stderr,
            )
    stages["datagen"] = {"done": time.time()}


def _registered_version(name: str, run_id: str, uri: str) -> int | None:
    mlflow.set_tracking_uri(uri)
    try:
        versions = mlflow.MlflowClient().search_model_versions(f"name='{name}'")
    except mlflow.exceptions.MlflowException:
        return None
    mine = [int(v.version) for v in versions if v.run_id == run_id]
    return max(mine) if mine else None


def stage_train(cfg: DemoConfig, layout: Layout, stages: dict) -> int:
    """torchrun DDP training; skipped when the checkpoint is final and registered, resumed from
    the last checkpoint otherwise. -> the registered version."""
    t = cfg.train
    ckpt = layout.root / "checkpoints" / "last.pt"
    if ckpt.is_file():
        payload = torch.load(ckpt, weights_only=True, map_location="cpu")
        version = _registered_version(
            t.model_name, payload.get("mlflow_run_id", ""), t.tracking_uri
        )
        if payload.get("step") == payload.get("total_steps") and version is not None:
            print(
                f"   finished and registered as {t.model_name} v{version}: skipped", file=sys.stderr
            )
            return version
        print(f"   resuming from step {payload.get('step')}", file=sys.stderr)
    config_file = layout.root / "train.yaml"
    config_file.write_text(yaml.safe_dump(config_to_dict(t), sort_keys=False))
    cmd = torchrun_command(cfg.nproc, config_file, resume=True)
    env = {**os.environ, "OMP_NUM_THREADS": os.environ.get("OMP_NUM_THREADS", "1")}
    if run_torchrun(cmd, env=env) != 0:
        raise RuntimeError("training failed; rerun the same command to resume it")
    payload = torch.load(ckpt, weights_only=True, map_location="cpu")
    version = _registered_version(t.model_name, payload["mlflow_run_id"], t.tracking_uri)
    if version is None:
        raise RuntimeError(f"training finished but registered no version of {t.model_name}")
    stages["train"] = {"version": version, "run_id": payload["mlflow_run_id"]}
    return version


def stage_evaluate(cfg: DemoConfig, layout: Layout, stages: dict, version: int) -> dict:
    """The Ray evaluator on the test shards; skipped when this version was evaluated with this
    config (its table is reused)."""
    e = cfg.evaluate
    key = {"version": version, "config_hash": config_hash(e)}
    table_file = Path(e.out) / "table.json"
    done = stages.get("evaluate", {})
    if {k: done.get(k) for k in key} == key and table_file.is_file():
        print(f"   version {version} already evaluated: skipped", file=sys.stderr)
        return done | {"table": json.loads(table_file.read_text())}
    result = evaluate(e)
    stages["evaluate"] = key | {
        "run_id": result["run_id"],
        "promoted": result["promoted"],
        "why": result["why"],
    }
    return stages["evaluate"] | {"table": result["table"]}


def run(cfg: DemoConfig, workdir: str | Path) -> dict:
    layout = Layout(Path(workdir).resolve())
    layout.root.mkdir(parents=True, exist_ok=True)
    cfg = resolve(cfg, layout)
    stages = _read_stages(layout)
    t0 = time.perf_counter()
    _banner(1, "datagen: Ray writes train / val / test shards")
    stage_datagen(cfg, layout, stages)
    _write_stages(layout, stages)
    length = f"{cfg.train.steps} steps" if cfg.train.steps else f"{cfg.train.epochs} epochs"
    _banner(2, f"train: torchrun, {cfg.nproc} DDP processes, {length}")
    version = stage_train(cfg, layout, stages)
    _write_stages(layout, stages)
    _banner(
        3,
        f"evaluate: {cfg.train.model_name} v{version} against "
        f"{', '.join(m for m in cfg.evaluate.methods if m != 'rocnet')}",
    )
    ev = stage_evaluate(cfg, layout, stages, version)
    _write_stages(layout, stages)
    return {
        "cfg": cfg,
        "layout": layout,
        "version": version,
        "evaluation": ev,
        "seconds": time.perf_counter() - t0,
    }


def print_summary(result: dict) -> None:
    cfg, layout, ev = result["cfg"], result["layout"], result["evaluation"]
    name = cfg.train.model_name
    alias = "champion" if ev.get("promoted") else "candidate"
    print(f"\nRoCNet demo: {name} v{result['version']}, {result['seconds']:.0f} s\n")
    print(summary_table(ev["table"]))
    print(f"\npromotion to @champion: {'yes' if ev.get('promoted') else 'no'} ({ev.get('why')})")
    print(
        f"report and pictures: {Path(cfg.evaluate.out) / 'report.md'} "
        f"(figures in {Path(cfg.evaluate.out) / 'figures'})"
    )
    uri = cfg.train.tracking_uri
    if uri.startswith("sqlite:///"):
        print(
            f"MLflow UI: mlflow ui --backend-store-uri {uri} --host 127.0.0.1 --port 5000 "
            "(then open http://127.0.0.1:5000)"
        )
    else:
        print(f"MLflow: {uri}")
    print(
        "register two files of your own with the trained model:\n"
        f"  MLFLOW_TRACKING_URI={uri} rocnet register a.ply b.ply "
        f"--model models:/{name}@{alias}"
    )
    print(f"outputs: {layout.root} (delete it to start from scratch)")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "The whole pipeline on the embedded generated shapes (no download), under --workdir; a "
        "rerun skips finished stages. Trailing key=value words override "
        "pipelines/configs/demo.yaml, e.g. train.steps=200 evaluate.workers=1."
    )
    p.add_argument(
        "--config", default=None, help="demo YAML (default: pipelines/configs/demo.yaml)"
    )
    p.add_argument("--workdir", default="runs/demo", help="where every output goes")


def main(args: argparse.Namespace) -> int:
    cfg = load_config(DemoConfig, args.config or DEFAULT_CONFIG, args.override)
    print_summary(run(cfg, args.workdir))
    return 0
