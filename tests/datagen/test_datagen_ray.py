"""Ray datagen end to end on a real local Ray, and the reader on the shards it writes."""

import dataclasses
import io
import json
import subprocess
import sys
import tarfile

import numpy as np
import pytest
import ray

from datagen.sources import SourceConfig
from pipelines.datagen import DatagenConfig, run
from pipelines.faults import DATAGEN_FAIL_ONCE as FAIL_ONCE_ENV
from rocnet.data import ReadStats, reader, take
from rocnet.geometry import apply_transform

# Slow: a real local Ray and its worker processes.
# `pytest -m 'not slow'` skips them for a quick loop.
pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def local_ray(tmp_path_factory):
    fail_dir = tmp_path_factory.mktemp("faults") / "armed"  # exists only while a test arms it
    ray.init(
        num_cpus=2,
        include_dashboard=False,
        log_to_driver=False,
        runtime_env={"env_vars": {FAIL_ONCE_ENV: str(fail_dir)}},
    )
    yield fail_dir
    ray.shutdown()


def config(out, **kw):
    base = DatagenConfig(
        source=SourceConfig(kind="generated", count=12),
        protocols={"partial_noise": 2.0, "clean": 1.0, "low_overlap_independent": 1.0},
        pairs_per_shape=2,
        shard_size=7,
        out=str(out),
        seed=11,
    )
    return dataclasses.replace(base, **kw)


def read_all(folder, stats=None):
    urls = sorted(str(p) for p in folder.glob("shard-*.tar"))
    return list(reader(urls, batch_size=1, stats=stats))


def test_shards_manifest_and_correspondences(local_ray, tmp_path):
    manifest = run(config(tmp_path), progress=False)
    assert manifest["num_samples"] == 24 and len(manifest["shards"]) == 4  # 7 + 7 + 7 + 3
    on_disk = json.loads((tmp_path / "manifest.json").read_text())
    assert on_disk["config_hash"] == manifest["config_hash"] and on_disk["config"]["seed"] == 11
    assert not list(tmp_path.glob(".*tmp"))
    batches = read_all(tmp_path)
    assert len(batches) == 24
    protocols = {b["meta"][0]["protocol"] for b in batches}
    assert protocols == {"partial_noise", "clean", "low_overlap_independent"}  # mixed
    shapes_per_shard = [
        {b["meta"][0]["shape"] for b in read_all_shard(tmp_path, i)} for i in range(3)
    ]
    assert all(len(s) > 3 for s in shapes_per_shard)  # shuffled across shapes
    for b in batches:
        src, tgt = b["src"][0].numpy(), b["tgt"][0].numpy()
        gt = b["gt"][0].numpy()
        rows, cols = np.nonzero(gt[:-1, :-1])
        err = np.linalg.norm(apply_transform(src[rows], b["pose"][0].numpy()) - tgt[cols], axis=1)
        bound = 0.05 + np.sqrt(3) * 0.05 if b["meta"][0]["protocol"] != "clean" else 1e-5
        assert err.max() <= bound
        assert np.allclose(np.linalg.norm(b["src_normals"][0].numpy(), axis=1), 1, atol=1e-4)


def read_all_shard(folder, i):
    return list(reader([str(folder / f"shard-{i:06d}.tar")]))


def test_same_config_same_bytes_and_a_rerun_skips_everything(local_ray, tmp_path):
    a = run(config(tmp_path / "a"), progress=False)
    b = run(config(tmp_path / "b"), progress=False)
    assert [s["sha256"] for s in a["shards"]] == [s["sha256"] for s in b["shards"]]
    again = run(config(tmp_path / "a"), progress=False)
    assert again["resumed_shards"] == len(a["shards"]) and again["shards"] == a["shards"]


def test_generated_shapes_made_in_ray_chunks_give_the_driver_made_shards(
    local_ray, tmp_path, monkeypatch
):
    """At scale the driver never makes or holds the generated shapes: Ray tasks make them in
    chunks. Whatever the chunking, the shards are byte for byte those of the shapes made in one
    piece by the driver."""
    from pipelines import datagen, shard_tasks

    monkeypatch.setattr(shard_tasks, "SHAPES_PER_CHUNK", 5)  # 12 shapes: chunks of 5, 5, 2
    chunks, count = shard_tasks.put_shapes(config(tmp_path).source)
    assert count == 12 and len(chunks) == 3
    chunked = run(config(tmp_path / "chunks"), progress=False)
    monkeypatch.setattr(datagen, "made_in_tasks", lambda src: False)  # the driver makes them
    one = run(config(tmp_path / "one"), progress=False)
    assert chunked["num_shapes"] == one["num_shapes"] == 12
    assert [s["sha256"] for s in chunked["shards"]] == [s["sha256"] for s in one["shards"]]


def test_an_organic_source_makes_its_shapes_in_ray_chunks(local_ray, tmp_path, monkeypatch):
    """``source.family: organic`` reaches the Ray tasks that make the shapes: the shards are of
    organic shapes, and byte for byte those of the same shapes made by the driver."""
    from pipelines import datagen, shard_tasks

    monkeypatch.setattr(shard_tasks, "SHAPES_PER_CHUNK", 3)  # 4 shapes: chunks of 3 and 1
    organic = SourceConfig(kind="generated", family="organic", count=4)
    kw = dict(source=organic, protocols={"partial_noise": 1.0}, pairs_per_shape=1)
    chunked = run(config(tmp_path / "chunks", **kw), progress=False)
    shapes = {b["meta"][0]["shape"] for b in read_all(tmp_path / "chunks")}
    assert len(shapes) == 4 and all(s.startswith("org") for s in shapes)
    monkeypatch.setattr(datagen, "made_in_tasks", lambda src: False)
    one = run(config(tmp_path / "one", **kw), progress=False)
    assert [s["sha256"] for s in chunked["shards"]] == [s["sha256"] for s in one["shards"]]
    plain = run(
        config(tmp_path / "plain", **{**kw, "source": SourceConfig(count=4)}), progress=False
    )
    assert [s["sha256"] for s in plain["shards"]] != [s["sha256"] for s in one["shards"]]


def test_a_worker_killed_while_writing_is_retried(local_ray, tmp_path):
    """Every shard task's first attempt writes half its shard and SIGKILLs its worker; the run
    completes with every shard, no partial or temporary file is left, and the bytes equal an
    uninterrupted run's."""
    local_ray.mkdir()  # arm the fault
    try:
        manifest = run(config(tmp_path / "out"), progress=False)
    finally:
        markers = list(local_ray.iterdir())
        for m in markers:
            m.unlink()
        local_ray.rmdir()
    assert len(markers) == len(manifest["shards"]) == 4  # every task died once
    assert manifest["num_samples"] == 24
    clean = run(config(tmp_path / "clean"), progress=False)
    assert [s["sha256"] for s in manifest["shards"]] == [s["sha256"] for s in clean["shards"]]
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]
    assert sorted(p.name for p in (tmp_path / "out").glob("*.tar")) == [
        s["name"] for s in manifest["shards"]
    ]


def test_reader_skips_a_corrupt_shard_and_bad_samples(local_ray, tmp_path):
    run(config(tmp_path, protocols={"partial_noise": 1.0}), progress=False)
    shard = tmp_path / "shard-000001.tar"
    shard.write_bytes(shard.read_bytes()[:5000])  # truncated
    # A shard with a pickled object array, one with a missing key, one with a wrong shape.
    good = read_all_shard(tmp_path, 0)[0]
    bad = tmp_path / "shard-000099.tar"
    with tarfile.open(bad, "w") as tar:
        for key, name, data in [
            ("k1", "src.npy", pickled_array()),
            ("k2", "src.npy", None),
            ("k3", "src.npy", npy(np.zeros((5, 2)))),
        ]:
            for k in ("src", "tgt", "src_normals", "tgt_normals", "corr", "pose"):
                value = (
                    npy(good[k][0].numpy())
                    if k not in ("corr", "pose")
                    else npy(np.zeros((0, 2), np.int32) if k == "corr" else np.eye(4))
                )
                if f"{k}.npy" == name:
                    if data is None:
                        continue
                    value = data
                add(tar, f"{key}.{k}.npy", value)
            add(tar, f"{key}.meta.json", b"{}")
    stats = ReadStats()
    batches = read_all(tmp_path, stats)
    assert stats.bad_shards >= 1 and stats.bad_samples == 3
    assert 7 + 7 + 3 <= len(batches) < 24  # the other shards are read in full
    assert any("pickle" in e or "not a plain array" in e for e in stats.errors)


def test_resampled_reader_gives_every_rank_the_same_steps(local_ray, tmp_path):
    run(config(tmp_path, protocols={"partial_noise": 1.0}, shard_size=5), progress=False)
    urls = sorted(str(p) for p in tmp_path.glob("shard-*.tar"))  # shards of 5, 5, ..., 4
    counts = []
    for rank in range(2):
        stream = reader(urls, batch_size=2, shuffle=8, resampled=True, rank=rank, world=2)
        batches = list(take(stream, 13))
        counts.append(len(batches))
        assert all(b["src"].shape == (2, 768, 3) for b in batches)
    assert counts == [13, 13]


SHARED = __import__("pathlib").Path(__file__).resolve().parents[3] / "shared" / "data"


@pytest.mark.skipif(not SHARED.is_dir(), reason="../shared/data is absent")
def test_real_scan_pairs_from_the_bunny(local_ray, tmp_path):
    cfg = config(
        tmp_path,
        source=SourceConfig(kind="bunny", path=str(SHARED / "bunny")),
        protocols={"real": 1.0},
        pairs_per_shape=1,
    )
    manifest = run(cfg, progress=False)
    assert manifest["num_samples"] == 2  # bun000 -> bun045 and back
    assert len(manifest["skipped_inputs"]) == 8  # listed in bun.conf, not in the folder
    for b in read_all(tmp_path):
        meta = b["meta"][0]
        assert meta["protocol"] == "real" and meta["partner"] != meta["shape"]
        rows, cols = np.nonzero(b["gt"][0].numpy()[:-1, :-1])
        assert len(rows) > 100
        moved = apply_transform(b["src"][0].numpy()[rows], b["pose"][0].numpy())
        d = np.linalg.norm(moved - b["tgt"][0].numpy()[cols], axis=1)
        assert d.max() <= meta["match_radius"] + 1e-6


def test_unreadable_inputs_and_too_small_shapes_are_recorded_and_skipped(local_ray, tmp_path):
    src = tmp_path / "src"
    (src / "good").mkdir(parents=True)
    rng = np.random.default_rng(0)
    for i in range(3):
        np.save(src / "good" / f"s{i}.npy", rng.normal(size=(1200, 3)))
    np.save(src / "good" / "tiny.npy", rng.normal(size=(100, 3)))  # too few for 1,024 points
    (src / "good" / "broken.ply").write_bytes(b"ply\ngarbage")
    cfg = config(
        tmp_path / "out",
        source=SourceConfig(kind="folder", path=str(src)),
        protocols={"partial_noise": 1.0},
        pairs_per_shape=1,
    )
    manifest = run(cfg, progress=False)
    assert manifest["num_samples"] == 3
    assert [s[0] for s in manifest["skipped_inputs"]] == ["good/broken.ply"]
    assert [s[0] for s in manifest["skipped_pairs"]] == ["good/tiny.npy"]
    assert "needs 1024" in manifest["skipped_pairs"][0][1]


def test_cli_refuses_an_unwritable_output_before_ray_starts(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("x")
    out = subprocess.run(
        [sys.executable, "-m", "pipelines.cli", "datagen", "--out", str(blocker / "shards")],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2 and "cannot write" in out.stderr
    assert "Ray" not in out.stderr
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipelines.cli",
            "datagen",
            "--source",
            "modelnet_h5",
            str(tmp_path / "missing"),
            "--out",
            str(tmp_path / "o"),
        ],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2 and "does not exist" in out.stderr


def npy(a):
    buf = io.BytesIO()
    np.save(buf, a)
    return buf.getvalue()


def pickled_array():
    buf = io.BytesIO()
    np.save(buf, np.array([{"x": 1}], dtype=object), allow_pickle=True)
    return buf.getvalue()


def add(tar, name, data):
    info = tarfile.TarInfo(name)
    info.size = len(data)
    tar.addfile(info, io.BytesIO(data))


def test_virtual_scans_mix_with_other_protocols_in_the_same_shards(local_ray, tmp_path):
    from datagen.pairs import ProtocolParams

    cfg = config(
        tmp_path,
        source=SourceConfig(kind="generated", count=6, points=8192),
        protocols={"virtual_scan": 1.0, "partial_noise": 1.0},
        params=ProtocolParams(num_points=256, partial_points=192),
    )
    manifest = run(cfg, progress=False)
    batches = read_all(tmp_path)
    assert len(batches) == manifest["num_samples"] >= 10
    metas = [b["meta"][0] for b in batches]
    assert {m["protocol"] for m in metas} == {"virtual_scan", "partial_noise"}
    for b, meta in zip(batches, metas, strict=True):
        if meta["protocol"] != "virtual_scan":
            continue
        assert 0.3 <= meta["overlap"] <= 1.0 and 20 <= meta["view_angle_deg"] <= 120
        src, tgt, gt = b["src"][0].numpy(), b["tgt"][0].numpy(), b["gt"][0].numpy()
        rows, cols = np.nonzero(gt[:-1, :-1])
        moved = apply_transform(src[rows], b["pose"][0].numpy())
        assert np.linalg.norm(moved - tgt[cols], axis=1).max() < meta["match_radius"]
