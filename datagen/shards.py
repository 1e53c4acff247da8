"""Turning pairs into webdataset shards: pure functions, free of Ray.

``shard_samples`` makes the samples of one shard from its plan (deterministic from the shard's
seed); ``write_shard`` writes them to a temporary file and renames it into place, so a reader
never sees a partial shard, and returns the shard's record for the manifest.
"""

from __future__ import annotations

import hashlib
import io
import subprocess
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import webdataset as wds

from datagen.pairs import (
    REAL_PROTOCOLS,
    Pair,
    ProtocolParams,
    make_pair,
    make_real_pair,
    turn_pair,
)
from datagen.sources import SourceShape
from rocnet.config import ModelConfig
from rocnet.data import encode_sample
from rocnet.geometry import apply_transform, scan_overlap
from rocnet.io import atomic_write
from rocnet.registration import prepare


@dataclass(frozen=True)
class PlanItem:
    shape: int  # index into the source's shapes
    protocol: str


def plan(
    num_shapes: int, pairs_per_shape: int, weights: dict[str, float], shard_size: int, seed: int
) -> list[list[PlanItem]]:
    """Every (shape, protocol) drawn by the protocol weights, shuffled globally, then cut into
    shards, so each shard mixes shapes, classes and protocols."""
    rng = np.random.default_rng([seed, 0xDA7A])
    names = sorted(weights)
    p = np.array([weights[k] for k in names], dtype=float)
    if (p < 0).any() or p.sum() <= 0:
        raise ValueError(f"protocol weights must be >= 0 with a positive sum, got {weights}")
    shapes = np.repeat(np.arange(num_shapes), pairs_per_shape)
    protocols = rng.choice(len(names), size=len(shapes), p=p / p.sum())
    order = rng.permutation(len(shapes))
    items = [PlanItem(int(shapes[i]), names[protocols[i]]) for i in order]
    return [items[i : i + shard_size] for i in range(0, len(items), shard_size)]


def shard_seed(seed: int, index: int) -> int:
    """The seed of shard ``index``: a function of (base seed, shard index) only."""
    return int(np.random.SeedSequence([seed, index]).generate_state(1)[0])


# Samples of the complete object stored with each synthetic pair (``shape.npy``, 24 kB), for
# the evaluator's errors up to symmetry (``rocnet.metrics.symmetric_errors``).
SHAPE_POINTS = 2048


def shape_sample(points: np.ndarray, seed: int, size: int = SHAPE_POINTS) -> np.ndarray:
    """``size`` of the object's (P, 3) surface samples (all when fewer), seeded."""
    rng = np.random.default_rng([seed, 0x5A4E])
    return points[rng.permutation(len(points))[:size]]


def pair_sample(pair: Pair, shape: SourceShape, cfg: ModelConfig, key: str, seed: int) -> dict:
    """A Pair -> an encoded sample. The normals are estimated on the normalised clouds (the
    frame ``register`` uses, where r = 0.3 is meant); normalising does not rotate, so they are
    the normals of the stored clouds too. Synthetic pairs carry ``shape_sample`` of the source
    shape (src's frame: the protocols move only the target); real scans do not."""
    prep = prepare(pair.src, pair.tgt, cfg)
    arrays = {
        "shape.npy": None if pair.protocol in REAL_PROTOCOLS else shape_sample(shape.points, seed),
        "src.npy": pair.src,
        "tgt.npy": pair.tgt,
        "src_normals.npy": prep.src_normals,
        "tgt_normals.npy": prep.tgt_normals,
        "corr.npy": pair.corr,
        "pose.npy": pair.transform,
    }
    meta = {
        **pair.meta,
        "shape": shape.name,
        "category": shape.category,
        "label": shape.label,
        "seed": seed,
        "tags": shape.tags,
    }
    return encode_sample(key, arrays, meta)


def shard_samples(
    shapes: list[SourceShape],
    items: list[PlanItem],
    index: int,
    seed: int,
    params: ProtocolParams,
    cfg: ModelConfig,
) -> tuple[list[dict], list[tuple[str, str]]]:
    """The encoded samples of shard ``index``, and the items skipped with their reasons."""
    samples, skipped, overlaps = [], [], {}  # overlaps: of real scan pairs, each measured once
    base = shard_seed(seed, index)
    for j, item in enumerate(items):
        shape = shapes[item.shape]
        rng = np.random.default_rng([base, j])
        try:
            if item.protocol in REAL_PROTOCOLS:
                pair = real_pair(shapes, item.shape, rng, params, item.protocol, overlaps)
            else:
                pair = make_pair(shape.points, item.protocol, rng, params)
        except ValueError as e:
            skipped.append((shape.name, str(e)))
            continue
        samples.append(pair_sample(pair, shape, cfg, f"{index:06d}_{j:05d}", base))
    return samples, skipped


def real_pair(
    shapes: list[SourceShape],
    index: int,
    rng,
    params: ProtocolParams,
    protocol: str = "real",
    overlaps: dict[tuple[int, int], float] | None = None,
) -> Pair:
    """Scan ``index`` against another scan of the source that shares at least
    ``params.min_overlap`` of the surface with it under their poses (``scan_overlap``), drawn at
    random among them (from a generator spawned off ``rng``, so the pair's own draws do not
    depend on how many there are); the target turned further by up to ``params.turn_deg``, as
    in ``make_pair``. ``meta`` records the partner and the overlap. ``real_low_overlap`` cuts
    both clouds to ``params.keep_ratio`` (``make_real_pair``). ``overlaps`` (scan index pair ->
    overlap), kept by a caller that makes many pairs, measures each scan pair once."""
    a = shapes[index]
    others = [
        j for j in (*range(index + 1, len(shapes)), *range(index)) if shapes[j].pose is not None
    ]
    if a.pose is None or not others:
        raise ValueError("protocol real needs at least two scans with poses (e.g. source scans)")
    overlaps = {} if overlaps is None else overlaps
    missing = [j for j in others if (index, j) not in overlaps]
    world = apply_transform(a.points, a.pose) if missing else None
    for j in missing:
        b = shapes[j]
        overlaps[index, j] = scan_overlap(world, apply_transform(b.points, b.pose))
    shared = [(shapes[j], overlaps[index, j]) for j in others]
    shared = [(s, o) for s, o in shared if o >= params.min_overlap]
    if not shared:
        raise ValueError(
            f"scan {a.name}: no other scan shares params.min_overlap = {params.min_overlap:g} "
            "of its surface"
        )
    b, overlap = shared[int(rng.spawn(1)[0].integers(len(shared)))]
    pair = make_real_pair(
        a.points,
        a.pose,
        b.points,
        b.pose,
        rng,
        params.num_points,
        max_angle_deg=params.max_angle_deg,
        max_translation=params.max_translation,
        keep_ratio=params.keep_ratio if protocol == "real_low_overlap" else 1.0,
    )
    pair.meta |= {"partner": b.name, "overlap": round(overlap, 4)}
    return turn_pair(pair, rng, params.turn_deg)


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def write_tar(fileobj, samples: list[dict]) -> None:
    # mtime=0 and fixed owner: two runs with the same config give byte-identical shards.
    with wds.TarWriter(fileobj, encoder=False, mtime=0.0) as sink:
        for sample in samples:
            sink.write(sample)


def write_shard(out: str, name: str, samples: list[dict]) -> dict:
    """Write one shard. ``out`` is a folder (atomic: temporary name, fsync, os.replace) or a
    ``pipe:COMMAND`` with ``{name}`` in it (the tar goes to the command's standard input, e.g.
    ``pipe:aws s3 cp - s3://bucket/shards/{name}``). Returns {name, count, sha256}."""
    if out.startswith("pipe:"):
        buf = io.BytesIO()
        write_tar(buf, samples)
        data = buf.getvalue()
        cmd = out[len("pipe:") :].format(name=name)
        subprocess.run(cmd, shell=True, input=data, check=True)
        return {"name": name, "count": len(samples), "sha256": hashlib.sha256(data).hexdigest()}
    path = Path(out) / name
    with atomic_write(path) as f:
        write_tar(f, samples)
    return {"name": name, "count": len(samples), "sha256": sha256_file(path)}
