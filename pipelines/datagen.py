"""``rocnet datagen``: source shapes -> shuffled, augmented pairs -> webdataset shards, on Ray.

    rocnet datagen --config pipelines/configs/datagen.yaml [--source KIND PATH] [--out DIR] [k=v]

Connects to ``RAY_ADDRESS`` when it is set, else starts a local Ray. Checks the source and the
output location before Ray starts.
"""

from __future__ import annotations

import argparse
import os
import sys
from dataclasses import dataclass, field
from pathlib import Path

from datagen.pairs import ALL_PROTOCOLS, ProtocolParams
from datagen.sources import SOURCE_KINDS, fingerprint, load_source, unseen_categories
from rocnet.config import ModelConfig, config_hash, config_to_dict, load_config

DEFAULT_CONFIG = Path(__file__).parent / "configs" / "datagen.yaml"


@dataclass(frozen=True)
class SourceConfig:
    kind: str = "generated"  # one of datagen.sources.SOURCE_KINDS
    path: str | None = None
    split: str = "train"  # train / test (ModelNet lists), ignored by other kinds
    unseen_categories: bool = False  # DCP / PRNet: train on labels 0-19, test on 20-39
    count: int = 240  # generated shapes
    seed: int = 0  # generated shapes
    points: int = 4096  # generated shapes: surface samples each (virtual scans want 16,384)


@dataclass(frozen=True)
class DatagenConfig:
    source: SourceConfig = field(default_factory=SourceConfig)
    protocols: dict = field(default_factory=lambda: {"partial_noise": 1.0})  # name -> weight
    pairs_per_shape: int = 4
    shard_size: int = 64
    seed: int = 0
    out: str = "runs/datagen/shards"
    num_cpus: int | None = None  # for a local Ray; ignored with RAY_ADDRESS
    params: ProtocolParams = field(default_factory=ProtocolParams)
    model: ModelConfig = field(default_factory=ModelConfig)  # the normals' r and K_nn

    def __post_init__(self) -> None:
        unknown = sorted(set(self.protocols) - set(ALL_PROTOCOLS))
        if unknown:
            raise ValueError(f"protocols: unknown {unknown}; known: {', '.join(ALL_PROTOCOLS)}")
        if self.source.kind not in SOURCE_KINDS:
            raise ValueError(f"source.kind: {self.source.kind!r} not in {SOURCE_KINDS}")
        if self.shard_size < 1 or self.pairs_per_shape < 1:
            raise ValueError("shard_size and pairs_per_shape must be >= 1")


def check_output(out: str) -> None:
    """Fail before Ray starts if a local output folder cannot be written."""
    if out.startswith("pipe:"):
        if "{name}" not in out:
            raise ValueError(f"--out {out!r}: a pipe: target needs a {{name}} placeholder")
        return
    path = Path(out)
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = path / ".write-test"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as e:
        raise ValueError(f"--out {out}: cannot write there ({e.strerror or e})") from None


def run(cfg: DatagenConfig, progress: bool = True) -> dict:
    import ray

    from datagen.distributed import generate

    src = cfg.source
    check_output(cfg.out)
    shapes, skipped = load_source(
        src.kind, src.path, src.split, count=src.count, seed=src.seed, points=src.points
    )
    if src.unseen_categories:
        shapes = unseen_categories(shapes, src.split)
    if not shapes:
        raise ValueError(f"source {src.kind} {src.path or ''}: no usable shapes ({skipped[:3]})")
    files = [p for p in Path(src.path).rglob("*") if p.is_file()] if src.path else []
    resolved = config_to_dict(cfg)
    extra = {
        "config": resolved,
        "config_hash": config_hash(cfg),
        "source_fingerprint": fingerprint(files) if files else f"generated:{src.count}:{src.seed}",
        "num_shapes": len(shapes),
        "skipped_inputs": [list(s) for s in skipped],
    }
    started = False
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS")
        ray.init(
            address=address or None,
            num_cpus=None if address else cfg.num_cpus,
            include_dashboard=False,
            log_to_driver=False,
        )
        started = True
    try:
        return generate(
            shapes, cfg.out, dict(cfg.protocols), cfg.pairs_per_shape, cfg.shard_size, cfg.seed,
            cfg.params, cfg.model, extra, progress,
        )  # fmt: skip
    finally:
        if started:
            ray.shutdown()


def main(args: argparse.Namespace) -> int:
    overrides = list(args.override)
    if args.source:
        kind, path = args.source
        overrides += [f"source.kind={kind}", f"source.path={path}"]
    if args.out:
        overrides.append(f"out={args.out}")
    cfg = load_config(DatagenConfig, args.config or DEFAULT_CONFIG, overrides)
    manifest = run(cfg)
    print(
        f"{manifest['num_samples']} pairs in {len(manifest['shards'])} shards at {cfg.out} "
        f"({manifest['resumed_shards']} already complete); "
        f"{len(manifest['skipped_inputs'])} inputs and "
        f"{len(manifest['skipped_pairs'])} pairs skipped"
    )
    return 0


if __name__ == "__main__":
    from rocnet.cli import main as cli_main

    sys.exit(cli_main(["datagen", *sys.argv[1:]]))
