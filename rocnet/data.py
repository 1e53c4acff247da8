"""The training-pair schema of the webdataset shards, and the reader that streams them.

A sample holds lower-case keys (webdataset lower-cases them anyway):

| key | content |
|---|---|
| ``src.npy``, ``tgt.npy`` | (N, 3), (M, 3) float32 points |
| ``src_normals.npy``, ``tgt_normals.npy`` | (N, 3), (M, 3) float32 PCA normals (eq. 1) |
| ``corr.npy`` | (K, 2) int32 true matches (src row, tgt row); the rest go to the dustbins |
| ``pose.npy`` | (4, 4) float64, maps src into tgt |
| ``shape.npy`` | optional: (S, 3) float32 samples of the whole object, in src's frame |
| ``meta.json`` | source shape, class, protocol, seed, crop and noise parameters |

``shape.npy`` serves the evaluator's errors up to symmetry; real scans have none.
Arrays are ``.npy`` bytes read with ``allow_pickle=False``; nothing is ever unpickled.

``webdataset`` belongs to the pipeline extra, so it is imported when a reader is built, not here.
"""

from __future__ import annotations

import hashlib
import io
import json
import logging
import re
import tarfile
from collections.abc import Iterable, Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch

from rocnet.geometry import apply_transform, make_transform, random_turn, turn_cloud
from rocnet.matching import dense_assignment
from rocnet.registration import normaliser

ARRAY_KEYS = ("src.npy", "tgt.npy", "src_normals.npy", "tgt_normals.npy", "corr.npy", "pose.npy")
SHAPE_KEY = "shape.npy"  # optional
log = logging.getLogger(__name__)


def encode_array(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.save(buf, np.ascontiguousarray(a), allow_pickle=False)
    return buf.getvalue()


def decode_array(data: bytes, name: str) -> np.ndarray:
    try:
        return np.load(io.BytesIO(data), allow_pickle=False)
    except ValueError as e:  # object arrays need pickle: refused
        raise ValueError(f"{name}: not a plain array ({e})") from None


def encode_sample(key: str, arrays: dict[str, np.ndarray], meta: dict) -> dict[str, bytes | str]:
    """A sample dict for ``webdataset.TarWriter`` (values already bytes)."""
    dtypes = {"corr.npy": np.int32, "pose.npy": np.float64}
    out: dict[str, bytes | str] = {"__key__": key}
    for k in ARRAY_KEYS:
        out[k] = encode_array(np.asarray(arrays[k], dtype=dtypes.get(k, np.float32)))
    if arrays.get(SHAPE_KEY) is not None:
        out[SHAPE_KEY] = encode_array(np.asarray(arrays[SHAPE_KEY], dtype=np.float32))
    out["meta.json"] = json.dumps(meta, sort_keys=True).encode()
    return out


def decode_sample(sample: dict) -> dict:
    """Raw webdataset sample -> dict of arrays + ``meta``; ValueError on anything malformed."""
    where = f"{sample.get('__url__', '?')}:{sample.get('__key__', '?')}"
    missing = [k for k in (*ARRAY_KEYS, "meta.json") if k not in sample]
    if missing:
        raise ValueError(f"{where}: missing key(s) {missing}")
    out = {k[:-4]: decode_array(sample[k], f"{where}:{k}") for k in ARRAY_KEYS}
    out["meta"] = json.loads(sample["meta.json"])
    if SHAPE_KEY in sample:
        shape = decode_array(sample[SHAPE_KEY], f"{where}:{SHAPE_KEY}")
        if shape.ndim != 2 or shape.shape[1] != 3:
            raise ValueError(f"{where}: shape has shape {shape.shape}, expected (S, 3)")
        out["shape"] = shape
    n, m = len(out["src"]), len(out["tgt"])
    shapes = {
        "src": (n, 3),
        "tgt": (m, 3),
        "src_normals": (n, 3),
        "tgt_normals": (m, 3),
        "pose": (4, 4),
    }
    for k, shape in shapes.items():
        if out[k].shape != shape:
            raise ValueError(f"{where}: {k} has shape {out[k].shape}, expected {shape}")
    corr = out["corr"]
    if corr.ndim != 2 or corr.shape[1] != 2:
        raise ValueError(f"{where}: corr has shape {corr.shape}, expected (K, 2)")
    if len(corr) and (corr.min() < 0 or corr[:, 0].max() >= n or corr[:, 1].max() >= m):
        raise ValueError(f"{where}: corr indices out of range")
    return out


def normalise_sample(sample: dict) -> dict:
    """Put a decoded sample in the frame ``register`` uses (``rocnet.registration.normaliser``):
    each cloud centred, both scaled by one factor; the pose follows. Normals are unchanged."""
    to_src, to_tgt, scale = normaliser(sample["src"], sample["tgt"])
    out = dict(sample)
    out["src"] = apply_transform(sample["src"], to_src).astype(np.float32)
    out["tgt"] = apply_transform(sample["tgt"], to_tgt).astype(np.float32)
    out["pose"] = to_tgt @ sample["pose"] @ np.linalg.inv(to_src)
    if "shape" in sample:
        out["shape"] = apply_transform(sample["shape"], to_src).astype(np.float32)
    out["meta"] = {**sample["meta"], "normalised_scale": scale}
    return out


def turn_target(sample: dict, rotation: np.ndarray) -> dict:
    """The sample with its target turned by (3, 3) ``rotation`` about the target's centroid:
    points and normals turn, the pose follows, the matches stay (PCA normals and eq. (1)'s
    sign turn with the cloud)."""
    out = dict(sample)
    tgt, out["pose"] = turn_cloud(sample["tgt"], sample["pose"], rotation)
    out["tgt"] = tgt.astype(np.float32)
    out["tgt_normals"] = (sample["tgt_normals"] @ rotation.T).astype(np.float32)
    return out


def turn_frame(sample: dict, rotation: np.ndarray) -> dict:
    """The sample seen in another frame: both clouds (points, and normals and the whole object
    where it has them) turned by one (3, 3) ``rotation`` about the frame's origin, the pose
    conjugated (G pose G^-1), the matches kept. The relative rotation keeps its angle; only the
    frame that both clouds share changes, so src is no longer in its source shape's own frame."""
    turn = make_transform(rotation, np.zeros(3))
    out = dict(sample)
    for k in ("src", "tgt", "shape"):
        if sample.get(k) is not None:
            out[k] = apply_transform(sample[k], turn).astype(sample[k].dtype)
    for k in ("src_normals", "tgt_normals"):
        if k in sample:
            out[k] = (sample[k] @ rotation.T).astype(sample[k].dtype)
    out["pose"] = turn @ sample["pose"] @ turn.T
    return out


class RandomTurns:
    """A webdataset map stage: each sample's target turned by ``random_turn(max_angle_deg)``
    (``turn_target``), from one seeded generator, so a stream read again from its start turns
    alike. ``RandomFrames`` turns whole pairs the same way."""

    key = "turn_deg"  # the setting named in errors

    def __init__(self, max_angle_deg: float, seed: int):
        if not 0 < max_angle_deg <= 180:
            raise ValueError(f"{self.key} must be in (0, 180] degrees, got {max_angle_deg}")
        self.max_angle_deg = max_angle_deg
        self.rng = np.random.default_rng(seed)

    def turn(self, sample: dict, rotation: np.ndarray) -> dict:
        return turn_target(sample, rotation)

    def __call__(self, sample: dict) -> dict:
        return self.turn(sample, random_turn(self.rng, self.max_angle_deg))


class RandomFrames(RandomTurns):
    """A webdataset map stage: each sample seen in a frame turned by
    ``random_turn(max_angle_deg)`` (``turn_frame``), seeded as ``RandomTurns``."""

    key = "frame_deg"

    def turn(self, sample: dict, rotation: np.ndarray) -> dict:
        return turn_frame(sample, rotation)


def move_source(sample: dict, start: np.ndarray) -> dict:
    """The sample with its source moved by (4, 4) ``start``, as a later network pass moves it
    (``rocnet.registration.match_and_pose``): points, normals and the whole object move, the
    pose follows (pose @ inv(start)), the matches stay."""
    out = dict(sample)
    out["src"] = apply_transform(sample["src"], start).astype(np.float32)
    out["src_normals"] = (sample["src_normals"] @ start[:3, :3].T).astype(np.float32)
    out["pose"] = sample["pose"] @ np.linalg.inv(start)
    if "shape" in sample:
        out["shape"] = apply_transform(sample["shape"], start).astype(np.float32)
    return out


class LaterPasses:
    """A webdataset map stage: a ``share`` of the samples posed as a later network pass sees
    them (``PoseConfig.passes``): the source moved by the true pose spoilt by an error E, so
    that the pair's pose becomes E, a rotation by U[0, ``max_angle_deg``] about a random axis
    through the target's centroid and a shift of up to ``max_offset`` (uniform in the ball),
    in the normalised frame's units. From one seeded generator, as ``RandomTurns``."""

    def __init__(self, share: float, max_angle_deg: float, max_offset: float, seed: int):
        if not 0 < share <= 1:
            raise ValueError(f"later_pass_share must be in (0, 1], got {share}")
        if not 0 < max_angle_deg <= 180:
            raise ValueError(f"later_pass_deg must be in (0, 180] degrees, got {max_angle_deg}")
        if max_offset < 0:
            raise ValueError(f"later_pass_offset must be >= 0, got {max_offset}")
        self.share, self.max_angle_deg, self.max_offset = share, max_angle_deg, max_offset
        self.rng = np.random.default_rng(seed)

    def __call__(self, sample: dict) -> dict:
        # every sample draws alike, posed or not, so the stream's draws do not depend on the share
        posed = self.rng.uniform() < self.share
        rotation = random_turn(self.rng, self.max_angle_deg)
        shift = self.rng.normal(size=3)
        shift *= self.max_offset * self.rng.uniform() ** (1 / 3) / np.linalg.norm(shift)
        if not posed:
            return sample
        centre = sample["tgt"].mean(0)
        error = make_transform(rotation, centre - rotation @ centre + shift)
        return move_source(sample, np.linalg.inv(error) @ sample["pose"])


def dense_gt(corr: np.ndarray, n: int, m: int) -> torch.Tensor:
    """(K, 2) true matches -> the dense (N+1, M+1) assignment the gap loss takes."""
    return dense_assignment(torch.as_tensor(corr), n, m)


def collate(samples: list[dict]) -> dict:
    """Stack same-sized samples into a batch: points and normals (B, N, 3), ``gt``
    (B, N+1, M+1), ``pose`` (B, 4, 4), and the lists of ``meta`` and ``shape`` (each (S, 3),
    or None where the sample has none)."""
    sizes = {(len(s["src"]), len(s["tgt"])) for s in samples}
    if len(sizes) != 1:
        raise ValueError(f"cannot batch clouds of different sizes {sorted(sizes)}; use batch 1")
    batch = {
        k: torch.as_tensor(np.stack([s[k] for s in samples]), dtype=torch.float32)
        for k in ("src", "tgt", "src_normals", "tgt_normals")
    }
    n, m = sizes.pop()
    batch["gt"] = torch.stack([dense_gt(s["corr"], n, m) for s in samples])
    batch["pose"] = torch.as_tensor(np.stack([s["pose"] for s in samples]))
    batch["meta"] = [s["meta"] for s in samples]
    batch["shape"] = [s.get("shape") for s in samples]
    return batch


@dataclass
class ReadStats:
    """Bad shards and samples seen by a reader (per process)."""

    bad_shards: int = 0
    bad_samples: int = 0
    errors: list[str] = field(default_factory=list)

    def shard_handler(self, exn: Exception) -> bool:
        self.bad_shards += 1
        self._log("skipping corrupt shard", exn)
        return True  # keep going

    def sample_handler(self, exn: Exception) -> bool:
        self.bad_samples += 1
        self._log("skipping bad sample", exn)
        return True

    def _log(self, what: str, exn: Exception) -> None:
        message = f"{what}: {type(exn).__name__}: {exn}"
        if len(self.errors) < 100:
            self.errors.append(message)
        log.warning(message)


def split_by_rank(urls: list[str], rank: int, world: int) -> list[str]:
    """Shards of one DDP rank for a finite pass (every rank must get at least one)."""
    if world > len(urls):
        raise ValueError(f"{len(urls)} shards cannot be split over {world} ranks")
    return urls[rank::world]


def reader(
    urls: list[str],
    batch_size: int = 1,
    shuffle: int = 0,
    resampled: bool = False,
    rank: int = 0,
    world: int = 1,
    seed: int = 0,
    stats: ReadStats | None = None,
    normalize: bool = False,
    turn_deg: float = 0.0,
    later_pass: tuple[float, float, float] | None = None,
    frame_deg: float = 0.0,
) -> Iterable[dict]:
    """A webdataset pipeline over ``urls`` (local paths or ``pipe:`` URLs) -> batches.

    ``resampled=True`` (training): each rank draws shards with replacement from all of them,
    seeded by (seed, rank), forever; the training loop takes exactly its step count, so every
    rank runs the same number of steps whatever the shard sizes. ``resampled=False``
    (evaluation): one pass over this rank's share of the shards (``split_by_rank``).
    Corrupt shards and malformed samples are skipped, counted in ``stats`` and logged.
    ``normalize=True`` yields samples in ``register``'s frame (``normalise_sample``), as
    training and validation want them. ``turn_deg > 0`` (training augmentation) turns each
    target by up to that many degrees about a random axis (``RandomTurns``), seeded by
    (seed, rank). ``later_pass`` = (share, max degrees, max offset) (training augmentation)
    poses that share of the pairs as a later network pass sees them, after the turns
    (``LaterPasses``), seeded by (seed, rank) as well. ``frame_deg > 0`` (training
    augmentation, or an evaluation in other frames) then turns each pair as a whole, both clouds
    by one rotation of up to that many degrees (``RandomFrames``), seeded by (seed, rank).
    """
    import webdataset as wds

    stats = stats if stats is not None else ReadStats()
    for name, deg in (("turn_deg", turn_deg), ("frame_deg", frame_deg)):
        if not 0 <= deg <= 180:
            raise ValueError(f"{name} must be in [0, 180] degrees, got {deg}")
    if not urls:
        raise ValueError("no shards to read")
    if resampled:
        shards = wds.ResampledShards(urls, seed=seed * 1_000_003 + rank, deterministic=True)
    else:
        shards = wds.SimpleShardList(split_by_rank(list(urls), rank, world))
    stages = [
        shards,
        wds.split_by_worker,
        wds.tarfile_to_samples(handler=stats.shard_handler),
    ]
    if shuffle > 0:
        stages.append(wds.shuffle(shuffle, seed=seed * 1_000_003 + rank))
    stages += [
        wds.map(decode_sample, handler=stats.sample_handler),
        *([wds.map(normalise_sample)] if normalize else []),
        *([wds.map(RandomTurns(turn_deg, seed * 1_000_003 + rank))] if turn_deg > 0 else []),
        *([wds.map(LaterPasses(*later_pass, seed * 1_000_003 + rank + 7))] if later_pass else []),
        *(
            [wds.map(RandomFrames(frame_deg, seed * 1_000_003 + rank + 13))]
            if frame_deg > 0
            else []
        ),
        wds.batched(batch_size, collation_fn=collate, partial=not resampled),
    ]
    pipeline = wds.DataPipeline(*stages)
    pipeline.stats = stats
    return pipeline


def _remote(url: str) -> bool:
    """A ``pipe:`` command or a URL with a scheme, which webdataset opens and we cannot stat."""
    return url.startswith("pipe:") or "://" in url


def shard_urls(spec: str) -> tuple[list[str], dict | None]:
    """A folder -> its shards (and manifest); one shard (a ``.tar`` file, a ``pipe:`` or other
    URL, brace notation as webdataset's: ``shard-{000000..000009}.tar``) -> those shards; a text
    file -> one URL per line; several of these separated by commas -> all their shards, with one
    manifest summing theirs where every part has one."""
    specs = re.split(r",(?![^{]*\})", spec)  # commas outside braces
    if len(specs) > 1:
        parts = [shard_urls(s.strip()) for s in specs if s.strip()]
        urls = [u for part, _ in parts for u in part]
        manifests = [m for _, m in parts]
        if any(m is None for m in manifests):
            return urls, None
        joined = "+".join(m["config_hash"] for m in manifests)
        merged = {
            "num_samples": sum(m["num_samples"] for m in manifests),
            "config_hash": hashlib.sha256(joined.encode()).hexdigest()[:16],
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
        if tarfile.is_tarfile(path):
            return [spec], None
        try:
            lines = path.read_text().splitlines()
        except UnicodeDecodeError:
            raise ValueError(
                f"shards {spec!r}: neither a shard (.tar) nor a text list of shard URLs"
            ) from None
        return [ln.strip() for ln in lines if ln.strip()], None
    if "{" in spec or _remote(spec):
        from webdataset.shardlists import expand_urls

        urls = expand_urls(spec)
        missing = [u for u in urls if not _remote(u) and not Path(u).is_file()]
        if missing:
            raise ValueError(
                f"shards {spec!r}: {len(missing)} of {len(urls)} shards do not exist, "
                f"such as {missing[0]}"
            )
        return urls, None
    raise ValueError(f"shards {spec!r}: no such folder, shard or URL list")


def take(batches: Iterable[dict], steps: int) -> Iterator[dict]:
    """Exactly ``steps`` batches from an endless (resampled) reader."""
    it = iter(batches)
    for _ in range(steps):
        yield next(it)
