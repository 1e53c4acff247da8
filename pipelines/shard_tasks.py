"""The Ray fan-out of datagen: one task per shard, retried, resumable, with a manifest.

``generate(shapes, out, protocol weights, ...)`` runs on the Ray the caller connected to
(``pipelines.ray_cluster``). A shard that already exists with its
record beside it is complete (shards are renamed into place only when whole) and is skipped, so a
run killed at any point resumes without duplicates.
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
from pipelines import faults
from rocnet.config import ModelConfig
from rocnet.io import JobError, atomic_write


def _record_path(out: str, name: str) -> Path:
    return Path(out) / f"{name}.json"


def _write_json(path: Path, data: dict) -> None:
    with atomic_write(path) as f:
        f.write(json.dumps(data, indent=2, sort_keys=True).encode())


@ray.remote(max_retries=3, retry_exceptions=True)
def shard_task(shapes, items, index: int, seed: int, out: str, params, cfg) -> dict:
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
    shapes,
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
    """Plan, skip the complete shards, run the rest as Ray tasks, write ``manifest.json``."""
    shards = plan(len(shapes), pairs_per_shape, weights, shard_size, seed)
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
    shapes_ref = ray.put(shapes)
    pending = {
        shard_task.remote(shapes_ref, items, index, seed, out, params, cfg): index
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
