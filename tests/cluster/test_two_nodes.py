"""A two-node Ray cluster on one machine, as on a real cluster: ``ray start --head``, then a
worker with ``ray start --address``, each with one CPU and its own temporary folder, and token
authentication on. The jobs run through ``RAY_ADDRESS`` from separate processes, exactly as
``cluster/README.md`` tells a user to try first. A worker node's raylet is killed mid-run: the
job still finishes, with every shard and every pair exactly once."""

from __future__ import annotations

import contextlib
import csv
import json
import os
import re
import secrets
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from rocnet.model import save_checkpoint
from tests.helpers import TINY

pytestmark = pytest.mark.slow
BIN = Path(sys.executable).parent


def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """Head and workers started with the ``ray`` command line; stopped at the end."""

    def __init__(self, root: Path):
        self.root = root
        self.port = free_port()
        self.env = {k: v for k, v in os.environ.items() if not k.startswith("RAY_")}
        self.env |= {
            "RAY_USAGE_STATS_ENABLED": "0",
            "MLFLOW_DISABLE_TELEMETRY": "true",
            "RAY_AUTH_MODE": "token",
            "RAY_AUTH_TOKEN": secrets.token_hex(16),
            "OMP_NUM_THREADS": "1",
        }
        self.address = f"127.0.0.1:{self.port}"
        self.workers = 0

    def ray(self, *args: str) -> None:
        out = subprocess.run(
            [str(BIN / "ray"), *args], env=self.env, capture_output=True, text=True, timeout=180
        )
        assert out.returncode == 0, out.stdout[-1500:] + out.stderr[-1500:]

    def start_head(self) -> None:
        self.ray(
            "start",
            "--head",
            f"--port={self.port}",
            "--num-cpus=1",
            "--node-ip-address=127.0.0.1",
            "--include-dashboard=false",
            f"--temp-dir={self.root / 'head'}",
            "--disable-usage-stats",
        )

    def add_worker(self) -> int:
        """Another node, with its own temp folder and raylet port; -> that port (by which its
        raylet is found)."""
        self.workers += 1
        port = free_port()
        self.ray(
            "start",
            f"--address={self.address}",
            "--num-cpus=1",
            "--node-ip-address=127.0.0.1",
            f"--temp-dir={self.root / f'w{self.workers}'}",
            f"--node-manager-port={port}",
        )
        return port

    def alive(self) -> int:
        script = "import ray; ray.init(); print('ALIVE', sum(n['Alive'] for n in ray.nodes()))"
        out = self.python(script)  # Ray may log to stdout too (e.g. "lagging heartbeats")
        counts = [ln.split()[1] for ln in out.stdout.splitlines() if ln.startswith("ALIVE ")]
        assert counts, f"no node count in the driver's output: {out.stdout[-1000:]!r}"
        return int(counts[-1])

    def wait_for_nodes(self, n: int, timeout: float = 60) -> None:
        deadline = time.time() + timeout
        while self.alive() < n:
            assert time.time() < deadline, f"fewer than {n} Ray nodes"
            time.sleep(1)

    def python(self, script: str) -> subprocess.CompletedProcess:
        out = subprocess.run(
            [sys.executable, "-c", script],
            env=self.job_env(),
            capture_output=True,
            text=True,
            timeout=120,
        )
        assert out.returncode == 0, out.stderr[-2000:]
        return out

    def job_env(self) -> dict:
        return self.env | {"RAY_ADDRESS": self.address}

    def rocnet(self, *args: str, cwd: Path) -> subprocess.Popen:
        return subprocess.Popen(
            [sys.executable, "-m", "pipelines.cli", *args],
            cwd=cwd,
            env=self.job_env(),
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )

    def stop(self) -> None:
        """This cluster's processes only (``ray stop`` would stop every Ray on the machine):
        those whose command line names its temp folders; their workers follow their raylet."""
        for pid in pids_with(str(self.root)):
            with contextlib.suppress(ProcessLookupError):
                os.kill(pid, signal.SIGKILL)
        shutil.rmtree(self.root, ignore_errors=True)


def pids_with(text: str) -> list[int]:
    out = subprocess.run(["ps", "-ww", "-eo", "pid,args"], capture_output=True, text=True).stdout
    return [int(ln.split()[0]) for ln in out.splitlines()[1:] if text in ln]


def raylet_pid(node_manager_port: int) -> int:
    """The raylet listening on ``node_manager_port`` (one node's)."""
    mark = f"node_manager_port={node_manager_port}"
    pids = [p for p in pids_with(mark) if p in pids_with("raylet")]
    assert pids, f"no raylet with {mark}"
    return pids[0]


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    root = Path("/tmp") / f"rocnet-2n-{os.getpid()}"  # short: Ray's socket paths have a limit
    c = Cluster(root)
    c.start_head()
    try:
        yield c
    finally:
        c.stop()


class Progress:
    """Reads a job's standard error (tqdm's bar) as it comes."""

    def __init__(self, proc: subprocess.Popen):
        self.proc, self.text = proc, ""
        self.thread = threading.Thread(target=self._read, daemon=True)
        self.thread.start()

    def _read(self) -> None:
        for chunk in iter(lambda: self.proc.stderr.read(64), ""):
            self.text += chunk

    def done(self) -> int:
        counts = re.findall(r"(\d+)/\d+ \[", self.text)
        return int(counts[-1]) if counts else 0

    def wait_for_actors(self, nodes: int, timeout: float = 300) -> None:
        deadline = time.time() + timeout
        while len(set(re.findall(r"an actor is up on node (\w+)", self.text))) < nodes:
            assert self.proc.poll() is None and time.time() < deadline, self.text[-3000:]
            time.sleep(0.2)

    def wait_for(self, pairs: int, timeout: float = 300) -> None:
        deadline = time.time() + timeout
        while self.done() < pairs:
            assert self.proc.poll() is None and time.time() < deadline, self.text[-3000:]
            time.sleep(0.2)


def shard_nodes(out: Path) -> set[str]:
    """The Ray nodes named by the shard records written so far."""
    nodes = set()
    for record in out.glob("shard-*.tar.json"):
        try:
            nodes.add(json.loads(record.read_text())["node_id"])
        except (ValueError, KeyError):  # being written
            pass
    return nodes


def wait(proc: subprocess.Popen, timeout: float = 600) -> tuple[str, str]:
    out, err = proc.communicate(timeout=timeout)
    assert proc.returncode == 0, err[-3000:]
    return out, err


def test_datagen_runs_on_both_nodes_and_survives_a_dead_worker_node(cluster, tmp_path):
    worker = cluster.add_worker()
    cluster.wait_for_nodes(2)
    out = tmp_path / "shards"
    # Enough shards that the head node alone takes several seconds (each node has one CPU): on
    # a fast machine the head wrote all of 16 small shards before the worker node's first task.
    job = cluster.rocnet(
        "datagen",
        "--out",
        str(out),
        "source.count=48",
        "pairs_per_shape=4",
        "shard_size=4",
        "source.points=2048",
        cwd=tmp_path,
    )
    # Kill the worker node's raylet once both nodes have written a shard.
    deadline = time.time() + 300
    while len(shard_nodes(out)) < 2:
        assert job.poll() is None, "the job ended before both nodes wrote a shard"
        assert time.time() < deadline, job.stderr.read()[-2000:]
        time.sleep(0.2)
    os.kill(raylet_pid(worker), signal.SIGKILL)
    wait(job)
    manifest = json.loads((out / "manifest.json").read_text())
    shards = sorted(p.name for p in out.glob("shard-*.tar"))
    assert manifest["num_samples"] == 192 and len(shards) == 48 == len(manifest["shards"])
    assert shards == sorted(s["name"] for s in manifest["shards"])  # each once
    assert len(shard_nodes(out)) == 2  # tasks ran on the head and on the worker
    assert {s["node_id"] for s in manifest["shards"]} == shard_nodes(out)


def test_the_evaluator_runs_on_both_nodes_and_loses_no_pair_to_a_dead_node(cluster, tmp_path):
    import torch

    from rocnet.model import RoCNet

    worker = cluster.add_worker()  # the previous test's worker is dead: a fresh one
    cluster.wait_for_nodes(2)
    torch.manual_seed(0)
    ckpt = tmp_path / "tiny.pt"
    save_checkpoint(ckpt, RoCNet(TINY).eval())
    # Enough pairs that the head's actor alone takes several seconds (about 25 ms a pair once
    # warm): the worker node's actor starts later, and a job of 40 pairs could end without it.
    # The network's pose alone: this untrained model's poses are never reliable, and the default
    # FPFH fallback would run on every pair.
    n = 400
    job = cluster.rocnet(
        "evaluate",
        "--model",
        str(ckpt),
        "--data",
        "partial_noise",
        "--methods",
        "rocnet",
        "icp",
        "--out",
        str(tmp_path / "report"),
        f"pairs={n}",
        "workers=2",
        "track=false",
        "source.count=8",
        "params.num_points=256",
        "params.partial_points=192",
        "pose.fallback=none",
        cwd=tmp_path,
    )
    progress = Progress(job)  # kill the worker node once both actors have scored pairs
    progress.wait_for_actors(2)
    progress.wait_for(progress.done() + 8)
    os.kill(raylet_pid(worker), signal.SIGKILL)
    assert job.wait(timeout=600) == 0, progress.text[-3000:]
    with (tmp_path / "report" / "pairs.csv").open(newline="") as f:
        rows = list(csv.DictReader(f))
    pairs = [(r["pair"], r["method"]) for r in rows]
    assert len(pairs) == len(set(pairs)) == 2 * n  # every pair once per method
    assert len({r["node_id"] for r in rows}) == 2
