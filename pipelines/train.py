"""DDP training on streamed shards, tracked in MLflow (rank 0), registered at the end.

torchrun-native (``env://``; gloo on CPU, NCCL on GPU). Launch with
``rocnet train --config pipelines/configs/train.yaml [--nproc N] [--resume] [key=value ...]``
or directly ``torchrun --nproc-per-node N pipelines/train.py --config ...``.

One loop in nanoGPT's order: model, optimizer, resume, then per step: lr, micro-steps (gradient
sync only on the last), clip, step, log, validate, checkpoint. Steps, not epochs, are counted;
every rank takes exactly the same number of batches from a resampled reader, so uneven shards
never hang DDP.
"""

from __future__ import annotations

import argparse
import hashlib
import itertools
import json
import math
import os
import signal
import sys
import time
from contextlib import nullcontext
from dataclasses import dataclass, field
from datetime import timedelta
from pathlib import Path

import numpy as np
import torch
import torch.distributed as dist
from tqdm import tqdm

from rocnet import precision
from rocnet.config import (
    ModelConfig,
    PoseConfig,
    config_hash,
    config_to_dict,
    from_dict,
    load_config,
)
from rocnet.data import ReadStats, reader, take
from rocnet.io import JobError
from rocnet.matching import gap_loss, mutual_max
from rocnet.metrics import matching_metrics, registration_metrics
from rocnet.model import RoCNet, load_checkpoint, save_checkpoint
from rocnet.ransac import ransac_pose
from rocnet.registration import select_matches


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
    tracking_uri: str = "sqlite:///runs/mlruns.db"  # MLFLOW_TRACKING_URI wins when set
    experiment: str = "rocnet"
    model_name: str = "rocnet"
    register: bool = True
    init_from: str | None = None  # fine-tune: start from this checkpoint's weights (same model)
    precision: str = "auto"  # fp32 | bf16 | auto (rocnet.precision)


def shard_urls(spec: str) -> tuple[list[str], dict | None]:
    """A folder -> its shards (and manifest); a text file -> one URL per line; several folders
    separated by commas -> all their shards, with one manifest summing theirs."""
    if "," in spec:
        parts = [shard_urls(s.strip()) for s in spec.split(",") if s.strip()]
        urls = [u for part, _ in parts for u in part]
        manifests = [m for _, m in parts]
        if any(m is None for m in manifests):
            return urls, None
        merged = {
            "num_samples": sum(m["num_samples"] for m in manifests),
            "config_hash": hashlib.sha256(
                "+".join(m["config_hash"] for m in manifests).encode()
            ).hexdigest()[:16],
            "parts": manifests,
        }
        return urls, merged
    path = Path(spec)
    if path.is_dir():
        urls = sorted(str(p) for p in path.glob("shard-*.tar"))
        if not urls:
            raise ValueError(f"shards {spec!r}: the folder holds no shard-*.tar")
        manifest = path / "manifest.json"
        return urls, json.loads(manifest.read_text()) if manifest.is_file() else None
    if path.is_file():
        return [ln.strip() for ln in path.read_text().splitlines() if ln.strip()], None
    raise ValueError(f"shards {spec!r}: no such folder or URL list")


def lr_at(step: int, total: int, cfg: TrainConfig) -> float:
    """Linear warmup, then cosine decay to lr * min_lr_ratio."""
    if step < cfg.warmup_steps:
        return cfg.lr * (step + 1) / cfg.warmup_steps
    progress = (step - cfg.warmup_steps) / max(1, total - cfg.warmup_steps)
    return cfg.lr * (
        cfg.min_lr_ratio + (1 - cfg.min_lr_ratio) * 0.5 * (1 + math.cos(math.pi * progress))
    )


def total_steps(cfg: TrainConfig, manifest: dict | None, world: int) -> int:
    if cfg.steps is not None:
        return cfg.steps
    if cfg.epochs is None or manifest is None:
        raise ValueError("set steps, or epochs with a shard folder that has a manifest.json")
    per_step = cfg.batch_size * cfg.grad_accum * world
    return max(1, math.ceil(cfg.epochs * manifest["num_samples"] / per_step))


# Seconds that forming the process group, and then any one collective, may take before the
# rank fails (torchrun then restarts the group, or the job ends with one line). Launchers set it.
TIMEOUT_ENV = "ROCNET_DIST_TIMEOUT"
DEFAULT_TIMEOUT_S = 300.0


def dist_timeout() -> timedelta:
    raw = os.environ.get(TIMEOUT_ENV, str(DEFAULT_TIMEOUT_S))
    try:
        seconds = float(raw)
    except ValueError:
        raise ValueError(f"{TIMEOUT_ENV}={raw!r}: expected a number of seconds") from None
    if seconds <= 0:
        raise ValueError(f"{TIMEOUT_ENV}={raw!r}: must be > 0")
    return timedelta(seconds=seconds)


def join_process_group(backend: str) -> None:
    """Join the torchrun (``env://``) process group, bounded by ``ROCNET_DIST_TIMEOUT``.

    torchrun's agent shares one TCPStore with every round of workers and does not prefix its
    keys by round. A group re-formed after an elastic restart would then read the first
    round's keys (the dead workers' gloo addresses and barrier counts) and either connect to
    ports nobody listens on or wait forever. Each restart therefore gets its own key prefix
    (``TORCHELASTIC_RESTART_COUNT``), and the wait is bounded by the timeout."""
    timeout = dist_timeout()
    rank, world = int(os.environ["RANK"]), int(os.environ["WORLD_SIZE"])
    attempt = os.environ.get("TORCHELASTIC_RESTART_COUNT", "0")
    try:
        store, rank, world = next(dist.rendezvous("env://", rank, world, timeout=timeout))
        store.set_timeout(timeout)
        store = dist.PrefixStore(f"rocnet/attempt-{attempt}", store)
        dist.init_process_group(backend, store=store, rank=rank, world_size=world, timeout=timeout)
    except (RuntimeError, dist.DistError) as e:
        where = f"{os.environ.get('MASTER_ADDR')}:{os.environ.get('MASTER_PORT')}"
        raise JobError(
            f"rank {rank}: the process group of {world} ranks did not form within "
            f"{timeout.total_seconds():g} s ({TIMEOUT_ENV}) at {where} ({type(e).__name__}: "
            f"{str(e).splitlines()[0][:200]})"
        ) from e


def init_weights(model: RoCNet, path: str, device: torch.device) -> None:
    """Load a checkpoint's weights into ``model`` (fine-tuning). The weights must fit this
    run's model; settings that hold no weights (the DGCNN graph, Sinkhorn's iterations) may
    differ, and the differences are printed."""
    payload = load_checkpoint(path, map_location=device)
    theirs = config_to_dict(from_dict(ModelConfig, payload["model_config"], where=path))
    ours = config_to_dict(model.config)
    try:
        model.load_state_dict(payload["model"])
    except RuntimeError as e:
        raise ValueError(
            f"init_from {path}: its weights do not fit this run's model ({str(e).splitlines()[0]})"
        ) from None
    changed = {k: (theirs[k], ours[k]) for k in ours if theirs[k] != ours[k]}
    print(f"[init_from] {path}" + (f"; changed: {changed}" if changed else ""), file=sys.stderr)


def inputs(batch: dict, device: torch.device) -> dict[str, torch.Tensor]:
    return {k: batch[k].to(device) for k in ("src", "tgt", "src_normals", "tgt_normals")}


def param_checksum(model: torch.nn.Module) -> str:
    h = hashlib.sha256()
    for p in model.state_dict().values():
        h.update(p.detach().cpu().contiguous().numpy().tobytes())
    return h.hexdigest()[:16]


@torch.no_grad()
def validate(model: RoCNet, urls: list[str], cfg: TrainConfig, device) -> dict[str, float]:
    """On the first ``val_batches`` pairs of the fixed validation shards: the gap loss, Table 5's
    matching metrics, and the registration metrics of mutual max + top K_c + RANSAC."""
    pose_cfg = PoseConfig()
    model.eval()
    preds, truths, losses, estimates, poses = [], [], [], [], []
    for batch in itertools.islice(reader(urls, batch_size=1, normalize=True), cfg.val_batches):
        with precision.autocast(cfg.precision, device):
            out = model(**inputs(batch, device))
        losses.append(gap_loss(out["log_assignment"], batch["gt"].to(device)).item())
        match = mutual_max(out["log_assignment"])[0][0].cpu().numpy()
        gt = batch["gt"][0, :-1].argmax(-1).numpy()
        gt[gt == batch["gt"].shape[-1] - 1] = -1
        preds.append(match)
        truths.append(gt)
        rows, cols, _ = select_matches(out["log_assignment"], pose_cfg.top_k)
        src, tgt = batch["src"][0].numpy(), batch["tgt"][0].numpy()
        est = ransac_pose(src[rows], tgt[cols], pose_cfg.ransac_iters,
                          pose_cfg.inlier_threshold, pose_cfg.seed, pose_cfg.refine)  # fmt: skip
        estimates.append(est.transform)  # identity when it failed: counted, not dropped
        poses.append(batch["pose"][0].numpy())
    model.train()
    if not preds:
        return {}
    m = matching_metrics(np.concatenate(preds), np.concatenate(truths))
    r = registration_metrics(np.stack(estimates), np.stack(poses))
    return (
        {f"val_{k}": v for k, v in m.items()}
        | {f"val_{k}": v for k, v in r.items()}
        | {"val_loss": float(np.mean(losses))}
    )


class Tracker:
    """MLflow on rank 0; metrics are buffered and survive a tracking server going away."""

    def __init__(self, cfg: TrainConfig, run_id: str | None, pending: list | None):
        import mlflow

        self.mlflow = mlflow
        uri = os.environ.get("MLFLOW_TRACKING_URI", cfg.tracking_uri)
        artifacts = None
        if uri.startswith("sqlite:///"):  # artifacts beside the database, not in the cwd
            db = Path(uri[len("sqlite:///") :]).resolve()
            db.parent.mkdir(parents=True, exist_ok=True)
            artifacts = (db.parent / "mlartifacts").as_uri()
        mlflow.set_tracking_uri(uri)
        try:
            if mlflow.get_experiment_by_name(cfg.experiment) is None:
                mlflow.create_experiment(cfg.experiment, artifact_location=artifacts)
            mlflow.set_experiment(cfg.experiment)
        except Exception as e:  # noqa: BLE001 - any failure here means "cannot track"
            raise ValueError(
                f"MLflow tracking server {uri!r} is unreachable ({type(e).__name__})"
            ) from None
        self.run = mlflow.start_run(run_id=run_id)
        now = int(time.time() * 1000)  # checkpoints of older versions kept (step, metrics)
        self.pending = [tuple(e) if len(e) == 3 else (e[0], now, e[1]) for e in pending or []]

    @property
    def run_id(self) -> str:
        return self.run.info.run_id

    def log(self, metrics: dict[str, float], step: int) -> None:
        # Stamped now, not when sent: a batch resent after a lost reply is then identical to
        # the one the server stored, and MLflow drops identical metrics (no duplicate steps).
        self.pending.append((step, int(time.time() * 1000), metrics))

    def flush(self) -> bool:
        from mlflow.entities import Metric

        if not self.pending:
            return True
        batch = [Metric(k, float(v), t, s) for s, t, m in self.pending for k, v in m.items()]
        try:
            for i in range(0, len(batch), 900):
                self.mlflow.MlflowClient().log_batch(self.run_id, metrics=batch[i : i + 900])
        except Exception as e:  # noqa: BLE001 - keep training, keep the metrics
            print(f"[rank 0] MLflow unavailable ({type(e).__name__}); {len(self.pending)} "
                  "metric steps kept for later", file=sys.stderr)  # fmt: skip
            return False
        self.pending.clear()
        return True


def train(cfg: TrainConfig, resume: bool = False) -> int:
    """The training loop of one rank. Under torchrun (``RANK`` set) it joins the ``env://``
    process group; under Ray Train the group already exists and is used as it is."""
    # -- process group -------------------------------------------------------------------------
    cuda = torch.cuda.is_available()
    owns_group = "RANK" in os.environ and not dist.is_initialized()
    if owns_group:
        join_process_group("nccl" if cuda else "gloo")
    distributed = dist.is_initialized()
    rank = dist.get_rank() if distributed else 0
    world = dist.get_world_size() if distributed else 1
    local = int(os.environ.get("LOCAL_RANK", 0))
    device = torch.device(f"cuda:{local}" if cuda else "cpu")
    if cuda:
        torch.cuda.set_device(device)
    out = Path(cfg.out_dir)
    ckpt_path = out / "checkpoints" / "last.pt"
    train_urls, manifest = shard_urls(cfg.train_shards)
    val_urls = shard_urls(cfg.val_shards)[0] if cfg.val_shards else []
    steps = total_steps(cfg, manifest, world)

    # -- model, optimizer, resume ----------------------------------------------------------------
    torch.manual_seed(cfg.seed)
    model = RoCNet(cfg.model).to(device).train()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    start, run_id, pending = 0, None, None
    if cfg.init_from and not (resume and ckpt_path.is_file()):
        init_weights(model, cfg.init_from, device)
    if resume and ckpt_path.is_file():
        payload = load_checkpoint(ckpt_path, map_location=device)
        model.load_state_dict(payload["model"])
        opt.load_state_dict(payload["optimizer"])
        start, run_id = int(payload["step"]), payload.get("mlflow_run_id")
        pending = json.loads(payload.get("pending_metrics", "[]"))
        torch.set_rng_state(payload["rng_cpu"])
    ddp = torch.nn.parallel.DistributedDataParallel(model) if distributed else model

    tracker = None
    if rank == 0:
        tracker = Tracker(cfg, run_id, pending)
        if run_id is None:
            flat = {f"{k}": v for k, v in _flatten(config_to_dict(cfg)).items()}
            tracker.mlflow.log_params(flat)
            tracker.mlflow.set_tags({
                "git_commit": _git_commit(), "config_hash": config_hash(cfg),
                "manifest_hash": (manifest or {}).get("config_hash", ""), "world_size": world,
            })  # fmt: skip

    def checkpoint(step: int) -> None:
        if rank == 0:
            try:
                _save(step)
            except OSError as e:
                raise JobError(f"checkpoint {ckpt_path} at step {step} cannot be written "
                               f"({e.strerror or e}); the last good checkpoint is kept: free "
                               "space, then rerun with --resume") from e  # fmt: skip

    def _save(step: int) -> None:
        if rank == 0:
            save_checkpoint(
                ckpt_path, model, optimizer=opt.state_dict(), step=step, total_steps=steps,
                rng_cpu=torch.get_rng_state(), mlflow_run_id=tracker.run_id,
                pending_metrics=json.dumps(tracker.pending), train_config=config_to_dict(cfg),
            )  # fmt: skip

    # -- the loop --------------------------------------------------------------------------------
    stats = ReadStats()
    # One deterministic stream per rank; a resumed run reads past the batches it consumed
    # before, so it sees what an uninterrupted run would (decoding is cheap next to a step).
    stream = reader(train_urls, cfg.batch_size, cfg.shuffle, resampled=True, rank=rank,
                    world=world, seed=cfg.seed, stats=stats, normalize=True)  # fmt: skip
    consumed = start * cfg.grad_accum
    batches = take(itertools.islice(stream, consumed, None), (steps - start) * cfg.grad_accum)
    autocast = precision.autocast(cfg.precision, device)
    t_last, samples = time.perf_counter(), 0
    bar = tqdm(total=steps, initial=start, desc="train", unit="step", disable=rank != 0,
               file=sys.stderr, mininterval=2.0)  # fmt: skip
    try:
        for step in range(start, steps):
            lr = lr_at(step, steps, cfg)
            for group in opt.param_groups:
                group["lr"] = lr
            _maybe_die(step, rank)
            loss_sum = 0.0
            for micro in range(cfg.grad_accum):
                batch = next(batches)
                sync = micro == cfg.grad_accum - 1 or not distributed
                with nullcontext() if sync else ddp.no_sync(), autocast:
                    out_ = ddp(**inputs(batch, device))
                    loss = gap_loss(
                        out_["log_assignment"].float(), batch["gt"].to(device), cfg.model.gap_alpha
                    )
                (loss / cfg.grad_accum).backward()
                loss_sum += loss.item() / cfg.grad_accum
                samples += len(batch["meta"])
            torch.nn.utils.clip_grad_norm_(model.parameters(), cfg.grad_clip)
            opt.step()
            opt.zero_grad(set_to_none=True)

            if rank == 0:
                now = time.perf_counter()
                tracker.log(
                    {"loss": loss_sum, "lr": lr, "samples_per_s": samples * world / (now - t_last)},
                    step,
                )
                t_last, samples = now, 0
                bar.update(1)
                bar.set_postfix(loss=f"{loss_sum:.3f}", refresh=False)
                if val_urls and cfg.val_every and (step + 1) % cfg.val_every == 0:
                    tracker.log(validate(model, val_urls, cfg, device), step)
                if (step + 1) % cfg.log_every == 0:
                    tracker.flush()
            if cfg.checkpoint_every and (step + 1) % cfg.checkpoint_every == 0:
                checkpoint(step + 1)

    finally:
        bar.close()  # before any error message, so it starts on its own line
    # -- the end: final checkpoint, artifacts, registration --------------------------------------
    checkpoint(steps)
    out.mkdir(parents=True, exist_ok=True)
    rank_file = out / "ranks" / f"rank-{rank}.json"
    rank_file.parent.mkdir(parents=True, exist_ok=True)
    rank_file.write_text(json.dumps({
        "rank": rank, "steps": steps, "param_checksum": param_checksum(model),
        "bad_shards": stats.bad_shards, "bad_samples": stats.bad_samples,
    }))  # fmt: skip
    if rank == 0:
        if val_urls:
            tracker.log(validate(model, val_urls, cfg, device), steps - 1)
        while not tracker.flush():
            time.sleep(5)
        import yaml

        (out / "config.yaml").write_text(yaml.safe_dump(config_to_dict(cfg), sort_keys=False))
        tracker.mlflow.log_artifact(str(out / "config.yaml"))
        if manifest is not None:
            tracker.mlflow.log_dict(manifest, "manifest.json")
        tracker.mlflow.log_artifact(str(ckpt_path), "checkpoints")
        if cfg.register:
            from rocnet.registry import log_and_register

            version = log_and_register(ckpt_path, cfg.model_name)
            print(f"registered {cfg.model_name} version {version} as @candidate "
                  f"(run {tracker.run_id})")  # fmt: skip
        tracker.mlflow.end_run()
    if distributed:
        dist.barrier()
    if owns_group:
        dist.destroy_process_group()
    return 0


def ray_train_loop(config: dict) -> None:
    """Ray Train's ``train_loop_per_worker``: the same loop, on the group Ray Train set up."""
    import ray.train

    os.environ["LOCAL_RANK"] = str(ray.train.get_context().get_local_rank())
    train(from_dict(TrainConfig, config["train_config"]), config["resume"])


def train_on_ray(cfg_path: str | None, overrides: list[str], resume: bool, workers: int,
                 use_gpu: bool) -> int:  # fmt: skip
    """Run ``ray_train_loop`` on ``workers`` Ray Train workers (``RAY_ADDRESS``, else a local
    Ray). The config is resolved here first, so a bad key fails before any worker starts."""
    import ray
    from ray.train import RunConfig, ScalingConfig
    from ray.train.torch import TorchTrainer

    cfg = load_config(TrainConfig, cfg_path, overrides)
    shard_urls(cfg.train_shards)  # fail early on a missing shard folder
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS")
        ray.init(address=address or None, include_dashboard=False, log_to_driver=True)
    from pipelines import train as module  # by reference, not by value from __main__

    out = Path(cfg.out_dir).resolve()
    trainer = TorchTrainer(
        module.ray_train_loop,
        train_loop_config={"train_config": config_to_dict(cfg), "resume": resume},
        scaling_config=ScalingConfig(num_workers=workers, use_gpu=use_gpu),
        run_config=RunConfig(name="rocnet-train", storage_path=str(out / "ray")),
    )
    result = trainer.fit()  # raises when a worker fails
    if getattr(result, "error", None) is not None:
        raise RuntimeError(f"Ray Train failed: {result.error}")
    return 0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="pipelines/train.py")
    ap.add_argument("--config")
    ap.add_argument("--resume", action="store_true")
    ap.add_argument("--ray", type=int, metavar="WORKERS", help="run on Ray Train with N workers")
    ap.add_argument("--gpu", action="store_true", help="with --ray: one GPU per worker")
    args, extra = ap.parse_known_args(argv)
    if args.ray:
        return train_on_ray(args.config, extra, args.resume, args.ray, args.gpu)
    return train(load_config(TrainConfig, args.config, extra), args.resume)


# Fault-injection hook for tests: "FOLDER:STEP:RANK" makes that rank SIGKILL itself when it
# reaches STEP, once (a marker in FOLDER remembers it), as a lost node would.
KILL_ENV = "ROCNET_TRAIN_KILL_AT"


def _maybe_die(step: int, rank: int) -> None:
    spec = os.environ.get(KILL_ENV)
    if not spec:
        return
    folder, at, who = spec.rsplit(":", 2)
    marker = Path(folder) / "killed"
    if step == int(at) and rank == int(who) and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)


def _flatten(d: dict, prefix: str = "") -> dict:
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        if isinstance(v, dict):
            out.update(_flatten(v, key + "."))
        else:
            out[key] = v
    return out


def _git_commit() -> str:
    import subprocess

    try:
        return subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                              cwd=Path(__file__).parent, timeout=5).stdout.strip()  # fmt: skip
    except (OSError, subprocess.SubprocessError):
        return ""


if __name__ == "__main__":
    try:
        sys.exit(main())
    except ValueError as e:
        print(f"train: error: {' '.join(str(e).splitlines())}", file=sys.stderr)
        sys.exit(2)
    except JobError as e:
        print(f"train: failed: {' '.join(str(e).splitlines())}", file=sys.stderr)
        sys.exit(1)
