"""``rocnet train --ray N``: the same training loop on N Ray Train workers (``RAY_ADDRESS``, else
a local Ray). Ray Train forms the process group; ``train()`` uses it as it is."""

from __future__ import annotations

import os
from pathlib import Path

import ray.train
from ray.train import RunConfig, ScalingConfig
from ray.train.torch import TorchTrainer

from pipelines.ray_cluster import ray_session
from pipelines.train import TrainConfig, train
from rocnet.config import config_to_dict, from_dict, load_config
from rocnet.data import shard_urls


def train_loop(config: dict) -> None:
    """Ray Train's ``train_loop_per_worker``."""
    os.environ["LOCAL_RANK"] = str(ray.train.get_context().get_local_rank())
    train(from_dict(TrainConfig, config["train_config"]), config["resume"])


def train_on_ray(
    cfg_path: str | None, overrides: list[str], resume: bool, workers: int, use_gpu: bool
) -> int:
    """The config is resolved here first, so a bad key fails before any worker starts."""
    cfg = load_config(TrainConfig, cfg_path, overrides)
    shard_urls(cfg.train_shards)  # fail early on a missing shard folder
    out = Path(cfg.out_dir).resolve()
    with ray_session(log_to_driver=True):
        trainer = TorchTrainer(
            train_loop,
            train_loop_config={"train_config": config_to_dict(cfg), "resume": resume},
            scaling_config=ScalingConfig(num_workers=workers, use_gpu=use_gpu),
            run_config=RunConfig(name="rocnet-train", storage_path=str(out / "ray")),
        )
        result = trainer.fit()  # raises when a worker fails
    if getattr(result, "error", None) is not None:
        raise RuntimeError(f"Ray Train failed: {result.error}")
    return 0
