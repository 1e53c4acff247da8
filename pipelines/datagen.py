"""``rocnet datagen``: source shapes -> shuffled, augmented pairs -> webdataset shards, on Ray.

    rocnet datagen --config pipelines/configs/datagen.yaml [--source KIND PATH] [--out DIR] [k=v]

Connects to ``RAY_ADDRESS`` when it is set, else starts a local Ray. Checks the source and the
output location before Ray starts.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass, field
from pathlib import Path

from datagen.pairs import ALL_PROTOCOLS, ProtocolParams, check_params
from datagen.sources import SOURCE_KINDS, SourceConfig, fingerprint, load_shapes
from pipelines.ray_cluster import ray_session
from pipelines.shard_tasks import generate, made_in_tasks, put_shapes
from rocnet.config import ModelConfig, config_hash, config_to_dict, load_config

DEFAULT_CONFIG = Path(__file__).parent / "configs" / "datagen.yaml"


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
        check_params([name for name, w in self.protocols.items() if w > 0], self.params)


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
    src = cfg.source
    check_output(cfg.out)
    # Files are read and checked here, before Ray starts; generated shapes are made by Ray tasks.
    shapes, skipped = (None, []) if made_in_tasks(src) else load_shapes(src)
    files = [p for p in Path(src.path).rglob("*") if p.is_file()] if src.path else []
    extra = {
        "config": config_to_dict(cfg),
        "config_hash": config_hash(cfg),
        "source_fingerprint": fingerprint(files) if files else f"generated:{src.count}:{src.seed}",
        "skipped_inputs": [list(s) for s in skipped],
    }
    with ray_session(cfg.num_cpus):
        chunks, num_shapes = put_shapes(src, shapes)
        extra["num_shapes"] = num_shapes
        return generate(
            chunks,
            num_shapes,
            cfg.out,
            dict(cfg.protocols),
            cfg.pairs_per_shape,
            cfg.shard_size,
            cfg.seed,
            cfg.params,
            cfg.model,
            extra,
            progress,
        )


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Source shapes -> pairs under the configured protocols -> webdataset shards, one Ray "
        "task per shard. Uses RAY_ADDRESS when set, else a local Ray. Trailing key=value words "
        "override the config, e.g. pairs_per_shape=8."
    )
    p.add_argument("--config", default=None, help="YAML (default: pipelines/configs/datagen.yaml)")
    p.add_argument("--source", nargs=2, metavar=("KIND", "PATH"), help="override the source")
    p.add_argument("--out", help="output folder, or pipe:COMMAND with {name}")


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
