"""Checkpoint and resume for training: the weights, the optimizer, the step, the RNG, the MLflow
run and its unsent metrics, in one ``weights_only`` file (``rocnet.model.save_checkpoint``)."""

from __future__ import annotations

import hashlib
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import torch

from rocnet.config import ModelConfig, config_to_dict, from_dict
from rocnet.io import JobError
from rocnet.model import RoCNet, load_checkpoint, save_checkpoint


@dataclass
class Resumed:
    step: int = 0
    run_id: str | None = None
    pending: list = field(default_factory=list)  # metrics not yet sent to MLflow


def resume(path: Path, model: RoCNet, opt: torch.optim.Optimizer, device) -> Resumed:
    """Load the state of ``path`` into ``model`` and ``opt``."""
    payload = load_checkpoint(path, map_location=device)
    model.load_state_dict(payload["model"])
    opt.load_state_dict(payload["optimizer"])
    torch.set_rng_state(payload["rng_cpu"])
    pending = json.loads(payload.get("pending_metrics", "[]"))
    return Resumed(int(payload["step"]), payload.get("mlflow_run_id"), pending)


def save(
    path: Path,
    model: RoCNet,
    opt,
    step: int,
    total: int,
    run_id: str,
    pending: list,
    train_config: dict,
) -> None:
    """Write the training state (atomically); a failed write keeps the last good file."""
    try:
        save_checkpoint(
            path,
            model,
            optimizer=opt.state_dict(),
            step=step,
            total_steps=total,
            rng_cpu=torch.get_rng_state(),
            mlflow_run_id=run_id,
            pending_metrics=json.dumps(pending),
            train_config=train_config,
        )
    except OSError as e:
        raise JobError(
            f"checkpoint {path} at step {step} cannot be written ({e.strerror or e}); the last "
            "good checkpoint is kept: free space, then rerun with --resume"
        ) from e


FIRST_LAYER = "descriptor.convs.0."  # what ``dgcnn_input`` changes
LOCAL = "local."  # the FPFH input's MLP (``local_features``)


def init_weights(model: RoCNet, path: str, device: torch.device) -> None:
    """Load a checkpoint's weights into ``model`` (fine-tuning). The weights must fit this
    run's model; settings that hold no weights (the DGCNN graph, Sinkhorn's iterations) may
    differ, and the differences are printed. Two changes of shape are allowed:

    - a different ``dgcnn_input`` changes only the first DGCNN layer: that layer starts afresh
      and every other weight is loaded;
    - ``local_features: fpfh`` from a checkpoint without it: the FPFH input's MLP starts at
      zero (``rocnet.model.LocalFeatures``), so the model starts from the checkpoint's function;
    - more attention ``layers`` than the checkpoint's: its L layers are loaded into the first L,
      and each new one is appended as an identity (``AttentionLayer.start_as_identity``), so
      the deeper model starts from the checkpoint's function."""
    payload = load_checkpoint(path, map_location=device)
    theirs = config_to_dict(from_dict(ModelConfig, payload["model_config"], where=path))
    ours = config_to_dict(model.config)
    weights = payload["model"]
    fresh = [FIRST_LAYER] if theirs["dgcnn_input"] != ours["dgcnn_input"] else []
    weights = {k: v for k, v in weights.items() if not k.startswith(tuple(fresh))}
    if ours["local_features"] != "none" and theirs["local_features"] == "none":
        fresh.append(LOCAL)
    grown = list(range(theirs["layers"], ours["layers"]))  # empty unless ours is deeper
    new = tuple(fresh + [f"layers.{i}." for i in grown])
    try:
        missing, unexpected = model.load_state_dict(weights, strict=not new)
    except RuntimeError as e:
        raise ValueError(
            f"init_from {path}: its weights do not fit this run's model ({str(e).splitlines()[0]})"
        ) from None
    misfit = [k for k in missing if not k.startswith(new)] + list(unexpected)
    if misfit:
        raise ValueError(f"init_from {path}: its weights do not fit this run's model ({misfit})")
    for i in grown:
        model.layers[i].start_as_identity()
    changed = {k: (theirs[k], ours[k]) for k in ours if theirs[k] != ours[k]}
    print(
        f"[init_from] {path}"
        + (f"; changed: {changed}" if changed else "")
        + (f"; starts afresh: {', '.join(f + '*' for f in fresh)}" if fresh else "")
        + (f"; new identity layers: {grown}" if grown else ""),
        file=sys.stderr,
    )


def param_checksum(model: torch.nn.Module) -> str:
    """A short hash of the weights: equal on every rank after DDP training."""
    h = hashlib.sha256()
    for p in model.state_dict().values():
        h.update(p.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()[:16]
