"""The Ray fan-out of datagen: one task per shard, retried, resumable, with a manifest.

``put_shapes(source)`` puts the source's shapes in the object store in chunks (generated shapes
are made there by Ray tasks, in parallel, and never pass through the driver); ``generate(chunks,
num_shapes, out, protocol weights, ...)`` then runs one task per shard on the Ray the caller
connected to (``pipelines.ray_cluster``); each task maps the chunks without copying them. A
shard that already exists with its record beside it is complete (shards are renamed into place
only when whole) and is skipped, so a run killed at any point resumes without duplicates.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import ray
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from datagen.pairs import ProtocolParams
from datagen.shards import plan, shard_samples, shard_seed, write_shard, write_tar
from datagen.sources import SourceConfig, SourceShape, generated_shapes
from pipelines import faults
from rocnet.config import ModelConfig
from rocnet.io import JobError, atomic_write


def _record_path(out: str, name: str) -> Path:
    return Path(out) / f"{name}.json"


def _write_json(path: Path, data: dict) -> None:
    with atomic_write(path) as f:
        f.write(json.dumps(data, indent=2, sort_keys=True).encode())


SHAPES_PER_CHUNK = 256  # 256 generated shapes: about 3 s of one CPU, 12 MiB at 4,096 points


@ray.remote(max_retries=3, retry_exceptions=True)
def _generated_chunk(indices: range, seed: int, points: int, family: str) -> list[SourceShape]:
    with threadpool_limits(1):
        return generated_shapes(indices, seed, points, family)


def made_in_tasks(src: SourceConfig) -> bool:
    """Whether ``put_shapes`` makes this source's shapes in Ray tasks (generated shapes, 13 ms
    each) rather than taking them from the driver (files: 0.3 ms a ModelNet40 shape)."""
    return src.kind == "generated" and src.count >= 1 and not src.unseen_categories


def put_shapes(
    src: SourceConfig, shapes: list[SourceShape] | None = None
) -> tuple[list[ray.ObjectRef], int]:
    """The source's shapes as object-store chunks, and their count: ``shapes`` (read by the
    driver) as one chunk, or, when None, one Ray task per ``SHAPES_PER_CHUNK`` generated shapes,
    so that they are made in parallel and never pass through the driver."""
    if shapes is not None:
        return [ray.put(shapes)], len(shapes)
    step = SHAPES_PER_CHUNK
    chunks = [
        _generated_chunk.remote(
            range(a, min(a + step, src.count)), src.seed, src.points, src.family
        )
        for a in range(0, src.count, step)
    ]
    return chunks, src.count


@ray.remote(max_retries=3, retry_exceptions=True)
def shard_task(items, index: int, seed: int, out: str, params, cfg, *chunks) -> dict:
    shapes = [shape for chunk in chunks for shape in chunk]  # mapped from the store, no copy
    # One task per CPU: BLAS / OpenMP threads inside a task only contend with the other tasks
    # (a 768-point normal estimate is 12 ms single-threaded, 15 ms with two threads).
    with threadpool_limits(1):
        samples, skipped = shard_samples(shapes, items, index, seed, params, cfg)
    name = f"shard-{index:06d}.tar"
    fail_dir = faults.datagen_fail_dir()
    if fail_dir and not out.startswith("pipe:") and faults.first_time(fail_dir, f"attempt-{index}"):
        with atomic_write(Path(out) / name) as f:  # half a shard, then the worker dies
            write_tar(f, samples[: max(1, len(samples) // 2)])
            f.flush()
            faults.die()
    record = write_shard(out, name, samples)
    node = ray.get_runtime_context().get_node_id()  # where it ran: a multi-node run shows both
    record.update(seed=shard_seed(seed, index), skipped=skipped, node_id=node)
    if not out.startswith("pipe:"):
        _write_json(_record_path(out, name), record)
    return record


def generate(
    chunks: list[ray.ObjectRef],
    num_shapes: int,
    out: str,
    weights: dict[str, float],
    pairs_per_shape: int,
    shard_size: int,
    seed: int,
    params: ProtocolParams,
    cfg: ModelConfig,
    manifest_extra: dict,
    progress: bool = True,
) -> dict:
    """Plan, skip the complete shards, run the rest as Ray tasks, write ``manifest.json``.
    ``chunks``: the shapes, in order, as ``put_shapes`` gives them."""
    shards = plan(num_shapes, pairs_per_shape, weights, shard_size, seed)
    local = not out.startswith("pipe:")
    if local:
        Path(out).mkdir(parents=True, exist_ok=True)
    records: dict[int, dict] = {}
    todo = []
    for index, items in enumerate(shards):
        name = f"shard-{index:06d}.tar"
        rec = _record_path(out, name) if local else None
        if local and rec.is_file() and (Path(out) / name).is_file():
            records[index] = json.loads(rec.read_text())
        else:
            todo.append((index, items))
    pending = {
        shard_task.remote(items, index, seed, out, params, cfg, *chunks): index
        for index, items in todo
    }
    t0 = time.perf_counter()
    bar = tqdm(
        total=len(shards), initial=len(records), desc="datagen", unit="shard", disable=not progress
    )
    pairs, failed = 0, []
    while pending:
        done, _ = ray.wait(list(pending), num_returns=1)
        for ref in done:
            index = pending.pop(ref)
            try:
                record = ray.get(ref)
            except ray.exceptions.RayError as e:  # retried 3 times already: give up on it
                cause = getattr(e, "cause", None) or e
                failed.append(
                    f"shard-{index:06d}.tar: {type(cause).__name__}: "
                    f"{' '.join(str(cause).split())[:200]}"
                )
                continue
            records[index] = record
            pairs += record["count"]
            bar.update(1)
            bar.set_postfix(pairs_per_s=f"{pairs / (time.perf_counter() - t0):.1f}")
    bar.close()
    if failed:  # the complete shards stay (renamed into place only when whole): rerun resumes
        raise JobError(
            f"{len(failed)} of {len(shards)} shards failed after retries "
            f"({failed[0]}); the {len(records)} complete shards are kept and a rerun "
            "resumes from them"
        )
    ordered = [records[i] for i in range(len(shards))]
    manifest = {
        **manifest_extra,
        "shards": [
            {k: r.get(k) for k in ("name", "count", "sha256", "seed", "node_id")} for r in ordered
        ],
        "num_samples": sum(r["count"] for r in ordered),
        "skipped_pairs": [s for r in ordered for s in r.get("skipped", [])],
        "resumed_shards": len(shards) - len(todo),
    }
    if local:
        for stale in Path(out).glob(".shard-*.tmp"):  # left by writers killed mid-write
            stale.unlink(missing_ok=True)
        _write_json(Path(out) / "manifest.json", manifest)
    return manifest
