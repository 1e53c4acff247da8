"""``rocnet train``: DDP training on streamed shards, tracked in MLflow (rank 0), registered at the
end as ``models:/<model_name>@candidate``.

    rocnet train --config pipelines/configs/train.yaml [--nproc N] [--resume] [key=value ...]
    torchrun --nproc-per-node N pipelines/train.py --config ... [--resume]   # what it launches
    rocnet train --ray N ...                                                  # Ray Train

One loop in nanoGPT's order: model, optimizer, resume, then per step: lr, micro-steps (gradient
sync only on the last), clip, step, log, validate, checkpoint. Steps, not epochs, are counted;
every rank takes exactly the same number of batches from a resampled reader, so uneven shards
never hang DDP. The parts live beside it: ``process_group`` (ranks), ``checkpoints`` (resume),
``tracking`` (MLflow), ``validation``, and ``rocnet.data`` (the stream).
"""

from __future__ import annotations

import argparse
import itertools
import json
import math
import signal
import subprocess
import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass, field
from pathlib import Path

import torch
import yaml
from tqdm import tqdm

from pipelines import checkpoints, faults
from pipelines.process_group import Ranks
from pipelines.tracking import Tracker, flatten, git_commit, tracking_uri
from pipelines.validation import inputs, validate
from rocnet import precision
from rocnet.config import ModelConfig, config_hash, config_to_dict, load_config
from rocnet.data import ReadStats, reader, shard_urls, take
from rocnet.io import JobError
from rocnet.matching import gap_loss
from rocnet.model import RoCNet
from rocnet.registry import DEFAULT_TRACKING_URI, log_and_register


@dataclass(frozen=True)
class TrainConfig:
    train_shards: str = "runs/datagen/shards"  # a folder of shard-*.tar, or a list file of URLs
    val_shards: str | None = None
    model: ModelConfig = field(default_factory=ModelConfig)
    steps: int | None = None  # the run length in optimizer steps ...
    epochs: float | None = None  # ... or in epochs over the train manifest's sample count
    batch_size: int = 1
    grad_accum: int = 1
    lr: float = 1e-4  # paper: Adam, 1e-4
    warmup_steps: int = 100
    min_lr_ratio: float = 0.1  # cosine decay to lr * min_lr_ratio
    grad_clip: float = 1.0
    shuffle: int = 64
    seed: int = 0
    log_every: int = 10
    val_every: int = 100
    val_batches: int = 16
    checkpoint_every: int = 100
    out_dir: str = "runs/train"
    tracking_uri: str = DEFAULT_TRACKING_URI  # MLFLOW_TRACKING_URI wins when set
    experiment: str = "rocnet"
    model_name: str = "rocnet"
    register: bool = True
    # Fine-tune: start from this checkpoint's weights; the same model, or one with another
    # dgcnn_input or more attention layers (pipelines.checkpoints.init_weights).
    init_from: str | None = None
    precision: str = "auto"  # fp32 | bf16 | auto (rocnet.precision)
    # The FPFH input's MLP (model.local_features: fpfh) learns at lr times this. It starts at
    # zero, and at v24's fine-tuning rate it stayed below 1% of the descriptor's norm for 950
    # steps (docs/method.md, "FPFH in the descriptor").
    local_lr_scale: float = 1.0
    # Augmentation: each training target turned by up to this many degrees about a random axis
    # (rocnet.data.RandomTurns), as two real scans differ by their view change. 0: none.
    turn_deg: float = 0.0
    # Augmentation: this share of the training pairs posed as a later network pass sees them
    # (PoseConfig.passes): the source moved by the true pose spoilt by a turn of up to
    # later_pass_deg and a shift of up to later_pass_offset (rocnet.data.LaterPasses). 0: none.
    later_pass_share: float = 0.0
    later_pass_deg: float = 20.0
    later_pass_offset: float = 0.1
    # Augmentation: each training pair seen in a frame turned by up to this many degrees about a
    # random axis, both clouds alike (rocnet.data.RandomFrames): the relative pose keeps its
    # angle, but src leaves its source shape's own frame, as a user's scans are in no shape's
    # frame. 0: none (src in the shape's frame, as datagen makes it).
    frame_deg: float = 0.0


def lr_at(step: int, total: int, cfg: TrainConfig) -> float:
    """Linear warmup, then cosine decay to lr * min_lr_ratio."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    progress = (step - cfg.warmup_steps) / max(1, total - cfg.warmup_steps)
    cosine = 0.5 * (1 + math.cos(math.pi * progress))
    return cfg.lr * (cfg.min_lr_ratio + (1 - cfg.min_lr_ratio) * cosine)


def param_groups(model: torch.nn.Module, cfg: TrainConfig) -> list[dict]:
    """Adam's parameter groups: the FPFH input's MLP (``local.*``) at ``local_lr_scale``, every
    other weight at 1; each group's ``lr_scale`` multiplies the schedule's rate."""
    named = list(model.named_parameters())
    local = [p for n, p in named if n.startswith(checkpoints.LOCAL)]
    rest = [p for n, p in named if not n.startswith(checkpoints.LOCAL)]
    groups = [{"params": rest, "lr_scale": 1.0}]
    if local:
        groups.append({"params": local, "lr_scale": cfg.local_lr_scale})
    return groups


def total_steps(cfg: TrainConfig, manifest: dict | None, world: int) -> int:
    if cfg.steps is not None:
        return cfg.steps
    if cfg.epochs is None or manifest is None:
        raise ValueError("set steps, or epochs with a shard folder that has a manifest.json")
    per_step = cfg.batch_size * cfg.grad_accum * world
    return max(1, math.ceil(cfg.epochs * manifest["num_samples"] / per_step))


def train(cfg: TrainConfig, resume: bool = False) -> int:
    """The training loop of one rank (under torchrun, Ray Train, or alone)."""
    ranks = Ranks.join()
    rank, device = ranks.rank, ranks.device
    out = Path(cfg.out_dir)
    ckpt_path = out / "checkpoints" / "last.pt"
    train_urls, manifest = shard_urls(cfg.train_shards)
    val_urls = shard_urls(cfg.val_shards)[0] if cfg.val_shards else []
    steps = total_steps(cfg, manifest, ranks.world)

    # -- model, optimizer, resume ----------------------------------------------------------------
    torch.manual_seed(cfg.seed)
    model = RoCNet(cfg.model).to(device).train()
    opt = torch.optim.Adam(param_groups(model, cfg), lr=cfg.lr)
    state = checkpoints.Resumed()
    if resume and ckpt_path.is_file():
        state = checkpoints.resume(ckpt_path, model, opt, device)
    elif cfg.init_from:
        checkpoints.init_weights(model, cfg.init_from, device)
    ddp = torch.nn.parallel.DistributedDataParallel(model) if ranks.distributed else model
    tracker = None
    if rank == 0:
        tracker = Tracker(
            cfg.experiment, tracking_uri(cfg.tracking_uri), state.run_id, state.pending
        )
        if state.run_id is None:
            tracker.log_params(
                flatten(config_to_dict(cfg)),
                {
                    "git_commit": git_commit(),
                    "config_hash": config_hash(cfg),
                    "manifest_hash": (manifest or {}).get("config_hash", ""),
                    "world_size": ranks.world,
                },
            )

    def checkpoint(step: int) -> None:
        if rank == 0:
            checkpoints.save(
                ckpt_path,
                model,
                opt,
                step,
                steps,
                tracker.run_id,
                tracker.pending,
                config_to_dict(cfg),
            )

    # -- the loop --------------------------------------------------------------------------------
    stats = ReadStats()
    # One deterministic stream per rank; a resumed run reads past the batches it consumed
    # before, so it sees what an uninterrupted run would (decoding is cheap next to a step).
    stream = reader(
        train_urls,
        cfg.batch_size,
        cfg.shuffle,
        resampled=True,
        rank=rank,
        world=ranks.world,
        seed=cfg.seed,
        stats=stats,
        normalize=True,
        turn_deg=cfg.turn_deg,
        later_pass=(
            (cfg.later_pass_share, cfg.later_pass_deg, cfg.later_pass_offset)
            if cfg.later_pass_share > 0
            else None
        ),
        frame_deg=cfg.frame_deg,
    )
    consumed = state.step * cfg.grad_accum
    batches = take(itertools.islice(stream, consumed, None), (steps - state.step) * cfg.grad_accum)
    autocast = precision.autocast(cfg.precision, device)
    t_last, samples = time.perf_counter(), 0
    bar = tqdm(
        total=steps,
        initial=state.step,
        desc="train",
        unit="step",
        disable=rank != 0,
        file=sys.stderr,
        mininterval=2.0,
    )
    try:
        for step in range(state.step, steps):
            lr = lr_at(step, steps, cfg)
            for group in opt.param_groups:
                group["lr"] = lr * group.get("lr_scale", 1.0)  # none in older checkpoints
            faults.train_step(step, rank)
            loss_sum = 0.0
            for micro in range(cfg.grad_accum):
                batch = next(batches)
                sync = micro == cfg.grad_accum - 1 or not ranks.distributed
                with nullcontext() if sync else ddp.no_sync(), autocast:
                    logp = ddp(**inputs(batch, device))["log_assignment"].float()
                    loss = gap_loss(logp, batch["gt"].to(device), cfg.model.gap_alpha)
                (loss / cfg.grad_accum).backward()
                loss_sum += loss.item() / cfg.grad_accum
                samples += len(batch["meta"])
            torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            opt.zero_grad(set_to_none=True)

            if rank == 0:
                now = time.perf_counter()
                speed = samples * ranks.world / (now - t_last)
                tracker.log({"loss": loss_sum, "lr": lr, "samples_per_s": speed}, step)
                t_last, samples = now, 0
                bar.update(1)
                bar.set_postfix(loss=f"{loss_sum:.3f}", refresh=False)
                if val_urls and cfg.val_every and (step + 1) % cfg.val_every == 0:
                    tracker.log(
                        validate(model, val_urls, cfg.val_batches, cfg.precision, device), step
                    )
                if (step + 1) % cfg.log_every == 0:
                    tracker.flush()
            if cfg.checkpoint_every and (step + 1) % cfg.checkpoint_every == 0:
                checkpoint(step + 1)
    finally:
        bar.close()  # before any error message, so it starts on its own line

    # -- the end: final checkpoint, artifacts, registration --------------------------------------
    checkpoint(steps)
    rank_file = out / "ranks" / f"rank-{rank}.json"
    rank_file.parent.mkdir(parents=True, exist_ok=True)
    rank_file.write_text(
        json.dumps(
            {
                "rank": rank,
                "steps": steps,
                "param_checksum": checkpoints.param_checksum(model),
                "bad_shards": stats.bad_shards,
                "bad_samples": stats.bad_samples,
            }
        )
    )
    last_step_validated = state.step < steps and cfg.val_every and steps % cfg.val_every == 0
    if rank == 0:
        if val_urls and not last_step_validated:  # the final weights, validated once
            tracker.log(
                validate(model, val_urls, cfg.val_batches, cfg.precision, device), steps - 1
            )
        (out / "config.yaml").write_text(yaml.safe_dump(config_to_dict(cfg), sort_keys=False))
        tracker.finish(out / "config.yaml", manifest, ckpt_path)
        if cfg.register:
            version = log_and_register(ckpt_path, cfg.model_name)
            print(
                f"registered {cfg.model_name} version {version} as @candidate "
                f"(run {tracker.run_id})"
            )
        tracker.end()
    ranks.leave()
    return 0


# -- the command -----------------------------------------------------------------------------


def torchrun_command(
    nproc: int,
    config: str | None,
    resume: bool,
    max_restarts: int = 0,
    overrides: tuple[str, ...] = (),
) -> list[str]:
    """The torchrun line that runs this file on ``nproc`` local processes."""
    cmd = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--standalone",
        f"--nproc-per-node={nproc}",
        f"--max-restarts={max_restarts}",
        __file__,
    ]
    cmd += ["--config", str(config)] if config else []
    if resume or max_restarts:  # a restarted worker must continue, not start over
        cmd.append("--resume")
    return cmd + list(overrides)


STOP_SIGNALS = (signal.SIGTERM, signal.SIGINT, signal.SIGHUP)


def run_torchrun(cmd: list[str], env: dict[str, str] | None = None) -> int:
    """Runs ``cmd`` (``torchrun_command``) and returns its exit code. A stop sent to this process
    alone (``kill``, a scheduler's or Kubernetes' SIGTERM to the launcher) is passed on, so that
    torchrun stops its workers rather than leaving them training without a parent; they resume
    from the last checkpoint with ``--resume``."""
    child = subprocess.Popen(cmd, env=env)

    def forward(signum: int, _frame) -> None:
        child.send_signal(signum)

    try:
        previous = {s: signal.signal(s, forward) for s in STOP_SIGNALS}
    except ValueError:  # not the main thread: signals cannot be caught here
        previous = {}
    try:
        return child.wait()
    finally:
        for s, handler in previous.items():
            signal.signal(s, handler)


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Launches pipelines/train.py with torchrun (--standalone). Trailing key=value words "
        "override TrainConfig fields, e.g. steps=1000 model.dim=64."
    )
    p.add_argument("--config", default=None, help="YAML with TrainConfig fields")
    p.add_argument("--nproc", type=int, default=1, help="processes (torchrun) or Ray workers")
    p.add_argument(
        "--ray",
        action="store_true",
        help="run on Ray Train (TorchTrainer) instead of torchrun: RAY_ADDRESS, else a local Ray",
    )
    p.add_argument("--gpu", action="store_true", help="with --ray: one GPU per Ray worker")
    p.add_argument(
        "--max-restarts",
        type=int,
        default=0,
        help="torchrun: restart the workers this often after a failure (they resume from the "
        "last checkpoint)",
    )
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")


def main(args: argparse.Namespace) -> int:
    if args.ray:  # Ray Train's TorchTrainer runs the same loop function on Ray workers
        from pipelines.ray_train import train_on_ray  # imports this module: not at the top

        return train_on_ray(args.config, args.override, args.resume, args.nproc, args.gpu)
    # The local processes read the config and shards this one sees: refuse a bad config or a
    # missing shard folder here, in one line, before torchrun starts (Ray workers may see
    # storage this process does not, so --ray leaves the check to them).
    cfg = load_config(TrainConfig, args.config, args.override)
    for spec in (cfg.train_shards, cfg.val_shards):
        if spec:
            shard_urls(spec)
    cmd = torchrun_command(
        args.nproc, args.config, args.resume, args.max_restarts, tuple(args.override)
    )
    return run_torchrun(cmd)


def worker_main(argv: list[str] | None = None) -> int:
    """What torchrun runs in each process."""
    ap = argparse.ArgumentParser(prog="pipelines/train.py")
    ap.add_argument("--config")
    ap.add_argument("--resume", action="store_true")
    args, extra = ap.parse_known_args(argv)
    return train(load_config(TrainConfig, args.config, extra), args.resume)


if __name__ == "__main__":
    try:
        sys.exit(worker_main())
    except ValueError as e:
        print(f"train: error: {' '.join(str(e).splitlines())}", file=sys.stderr)
        sys.exit(2)
    except JobError as e:
        print(f"train: failed: {' '.join(str(e).splitlines())}", file=sys.stderr)
        sys.exit(1)
