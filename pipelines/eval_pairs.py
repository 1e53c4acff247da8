"""The evaluator's test pairs: read from datagen shards, or generated on the fly from a source
under named protocols (``real`` pairs real scans with their poses). Every pair has an id that is
unique in the run, so results can be keyed by it."""

from __future__ import annotations

import dataclasses
import itertools
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from datagen.pairs import ALL_PROTOCOLS, REAL_PROTOCOLS, make_pair
from datagen.shards import real_pair, shape_sample
from datagen.sources import load_shapes
from rocnet.config import config_hash, config_to_dict
from rocnet.data import reader, shard_urls, turn_frame
from rocnet.evaluation import EvalPair
from rocnet.geometry import random_turn


def is_shard_spec(data: str) -> bool:
    first = data.split(",")[0].strip()
    return first not in ALL_PROTOCOLS and (Path(first).exists() or "/" in first or "." in first)


def test_pairs(cfg) -> tuple[Iterator[EvalPair], dict | None, int | None]:
    """``cfg`` (an EvalConfig) -> (pairs, the data's manifest, how many pairs are expected),
    each pair seen in a turned frame where ``cfg.frame_deg`` > 0 (``turned_frames``)."""
    if not 0 <= cfg.frame_deg <= 180:
        raise ValueError(f"frame_deg must be in [0, 180] degrees, got {cfg.frame_deg}")
    if is_shard_spec(cfg.data):
        pairs, manifest = shard_pairs(cfg.data, cfg.max_pairs)
        total = (manifest or {}).get("num_samples")
        total = min(total, cfg.max_pairs) if total and cfg.max_pairs else total
    else:
        pairs, manifest = generated_pairs(cfg)
        total = cfg.pairs * len(manifest["protocols"])
    if cfg.frame_deg > 0:
        pairs = turned_frames(pairs, cfg.frame_deg, cfg.seed)
    return pairs, manifest, total


def turned_frames(pairs: Iterator[EvalPair], max_deg: float, seed: int) -> Iterator[EvalPair]:
    """Each pair seen in a frame turned by ``random_turn(max_deg)`` (``rocnet.data.turn_frame``:
    both clouds and the whole object alike, the pose conjugated), from one generator seeded by
    ``seed``: the same relative pose, but src out of its source shape's own frame, where
    datagen makes it and no user's scan is. ``meta["frame_deg"]`` records it."""
    rng = np.random.default_rng([seed, 13])
    for p in pairs:
        t = turn_frame(
            {"src": p.src, "tgt": p.tgt, "pose": p.pose, "shape": p.shape},
            random_turn(rng, max_deg),
        )
        meta = {**p.meta, "frame_deg": max_deg}
        yield dataclasses.replace(
            p, src=t["src"], tgt=t["tgt"], pose=t["pose"], shape=t["shape"], meta=meta
        )


def shard_pairs(spec: str, limit: int | None) -> tuple[Iterator[EvalPair], dict | None]:
    """Pairs from datagen shards, in shard order (a finite, deterministic pass)."""
    urls, manifest = shard_urls(spec)

    def pairs():
        for batch in itertools.islice(reader(urls, batch_size=1, normalize=False), limit):
            meta = batch["meta"][0]
            n, m = batch["src"].shape[1], batch["tgt"].shape[1]
            gt = batch["gt"][0, :n, :m].numpy()
            rows, cols = np.nonzero(gt > 0.5)
            yield EvalPair(
                id=f"{meta.get('shape', '?')}:{meta.get('seed', 0)}:{len(rows)}:{n}",
                protocol=meta.get("protocol", "unknown"),
                src=batch["src"][0].numpy(),
                tgt=batch["tgt"][0].numpy(),
                pose=batch["pose"][0].numpy().astype(np.float64),
                corr=np.stack([rows, cols], 1),
                meta=meta,
                shape=None if batch["shape"][0] is None else batch["shape"][0].astype(np.float64),
            )

    return unique_ids(pairs()), manifest


def unique_ids(pairs: Iterator[EvalPair]) -> Iterator[EvalPair]:
    seen: dict[str, int] = {}
    for p in pairs:
        k = seen.get(p.id, 0)
        seen[p.id] = k + 1
        if k:
            p.id = f"{p.id}#{k}"
        yield p


def generated_pairs(cfg) -> tuple[Iterator[EvalPair], dict]:
    """``cfg.pairs`` pairs per protocol of ``cfg.data`` from ``cfg.source``, each from its own
    seeded generator. A pair that a shape cannot make is recorded and skipped."""
    protocols = [p.strip() for p in cfg.data.split(",") if p.strip()]
    unknown = [p for p in protocols if p not in ALL_PROTOCOLS]
    if unknown:
        raise ValueError(
            f"--data: {unknown} is neither a shard folder nor a protocol "
            f"({', '.join(ALL_PROTOCOLS)})"
        )
    shapes, _ = load_shapes(cfg.source)
    skipped: list = []
    manifest = {
        "config_hash": config_hash(cfg.source),
        "source": config_to_dict(cfg.source),
        "protocols": protocols,
        "pairs": cfg.pairs,
        "seed": cfg.seed,
        "skipped_pairs": skipped,
    }

    def pairs():
        overlaps: dict = {}  # of real scan pairs, each measured once (real_pair)
        for k, protocol in enumerate(protocols):
            for i in range(cfg.pairs):
                rng = np.random.default_rng([cfg.seed, k, i])
                j = i % len(shapes)
                try:
                    if protocol in REAL_PROTOCOLS:
                        pair = real_pair(shapes, j, rng, cfg.params, protocol, overlaps)
                    else:
                        pair = make_pair(shapes[j].points, protocol, rng, cfg.params)
                except ValueError as e:  # this shape cannot make this pair: recorded, skipped
                    skipped.append([f"{protocol}:{shapes[j].name}:{i}", str(e)])
                    continue
                yield EvalPair(
                    f"{protocol}:{shapes[j].name}:{i}",
                    protocol,
                    pair.src,
                    pair.tgt,
                    pair.transform,
                    pair.corr,
                    pair.meta,
                    None
                    if protocol in REAL_PROTOCOLS
                    else shape_sample(shapes[j].points, cfg.seed),
                )

    return pairs(), manifest
