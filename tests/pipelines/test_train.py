"""Training through the real entry point: `rocnet train` -> torchrun -> DDP (gloo, 2 CPU ranks)
-> MLflow (sqlite) -> a registered pyfunc."""

import json
import os
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import mlflow
import numpy as np
import pytest
import torch
import yaml

from datagen.pairs import ProtocolParams, make_pair
from datagen.shapes import make_shape
from datagen.shards import plan, shard_samples, write_shard
from datagen.sources import load_generated
from rocnet.config import ModelConfig
from rocnet.geometry import rotation_angle_deg

# Slow: real torchrun launches (2 gloo ranks) and MLflow, each 10 to 90 s.
# `pytest -m 'not slow'` skips them for a quick loop.
pytestmark = pytest.mark.slow

TINY_MODEL = {
    "dim": 32,
    "layers": 2,
    "dgcnn_channels": [32, 32],
    "dgcnn_k": 10,
    "sinkhorn_iters": 10,
}


def write_shards(folder: Path, sizes: list[int], seed: int) -> None:
    """Shards of uneven sizes, straight from the datagen functions (no Ray needed here)."""
    shapes, _ = load_generated(6, seed=seed)
    params = ProtocolParams(num_points=128, partial_points=96)
    items = [it for shard in plan(6, 3, {"partial_noise": 1.0}, 100, seed) for it in shard]
    folder.mkdir(parents=True)
    pos = 0
    for i, n in enumerate(sizes):
        samples, _ = shard_samples(shapes, items[pos : pos + n], i, seed, params, ModelConfig())
        write_shard(str(folder), f"shard-{i:06d}.tar", samples)
        pos += n


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    root = tmp_path_factory.mktemp("train")
    write_shards(root / "train", [7, 3, 1], seed=0)  # uneven on purpose
    write_shards(root / "val", [4], seed=1)
    return root


def write_config(root: Path, name: str, **overrides) -> Path:
    cfg = {
        "train_shards": str(root / "train"),
        "val_shards": str(root / "val"),
        "model": TINY_MODEL,
        "steps": 24,
        "lr": 3e-3,
        "warmup_steps": 2,
        "log_every": 4,
        "val_every": 12,
        "val_batches": 4,
        "checkpoint_every": 6,
        "out_dir": str(root / name),
        "tracking_uri": f"sqlite:///{root / 'mlruns.db'}",
        "model_name": name,
        **overrides,
    }
    path = root / f"{name}.yaml"
    path.write_text(yaml.safe_dump(cfg))
    return path


def launch_args(path: Path, *extra: str, nproc: int = 2, env=None) -> tuple[list[str], dict]:
    """The `rocnet train` command line for config ``path``, and its environment."""
    env = {**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true", **(env or {})}
    env.pop("MLFLOW_TRACKING_URI", None)
    cmd = [sys.executable, "-m", "pipelines.cli", "train", "--config", str(path)]
    return [*cmd, "--nproc", str(nproc), *extra], env


def train(root: Path, name: str, *extra: str, nproc: int = 2, timeout: int = 240, env=None):
    cmd, env = launch_args(write_config(root, name), *extra, nproc=nproc, env=env)
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env, cwd=root)


def client(root: Path) -> mlflow.MlflowClient:
    mlflow.set_tracking_uri(f"sqlite:///{root / 'mlruns.db'}")
    return mlflow.MlflowClient()


def test_two_ranks_train_track_and_register(data):
    out = train(data, "ddp")
    assert out.returncode == 0, out.stderr[-3000:]
    ranks = [json.loads((data / "ddp" / "ranks" / f"rank-{r}.json").read_text()) for r in (0, 1)]
    assert ranks[0]["param_checksum"] == ranks[1]["param_checksum"]  # DDP kept them identical
    assert ranks[0]["steps"] == ranks[1]["steps"] == 24  # uneven shards, no hang
    c = client(data)
    version = c.get_model_version_by_alias("ddp", "candidate")
    run = c.get_run(version.run_id)
    assert run.data.params["model.dim"] == "32" and run.data.params["lr"] == "0.003"
    assert run.data.tags["config_hash"] and "git_commit" in run.data.tags
    losses = [
        m.value for m in sorted(c.get_metric_history(run.info.run_id, "loss"), key=lambda m: m.step)
    ]
    assert len(losses) == 24
    assert np.mean(losses[-6:]) < 0.8 * np.mean(losses[:6]), losses
    assert c.get_metric_history(run.info.run_id, "val_precision")
    assert {
        "lr",
        "samples_per_s",
        "val_f1",
        "val_rmse_r",
        "val_recall_5deg_0.05",
        "val_kc_inlier_ratio",
    } <= set(run.data.metrics)
    artifacts = {a.path for a in c.list_artifacts(run.info.run_id)}
    assert {"config.yaml", "checkpoints"} <= artifacts
    # Checkpoints are plain containers: weights_only loading works.
    payload = torch.load(data / "ddp" / "checkpoints" / "last.pt", weights_only=True)
    assert payload["step"] == 24 and payload["mlflow_run_id"] == run.info.run_id
    # The registered pyfunc loads back and registers a pair.
    model = mlflow.pyfunc.load_model("models:/ddp@candidate")
    rng = np.random.default_rng(5)
    pair = make_pair(make_shape(4, 0).points, "clean", rng)
    result = model.predict({"src": pair.src, "tgt": pair.tgt})
    assert result["transform"].shape == (4, 4) and result["matches"].shape[1] == 2
    assert np.isfinite(rotation_angle_deg(result["transform"][:3, :3]))


def test_a_resumed_run_continues_in_the_same_mlflow_run(data):
    first = train(data, "resume", "steps=12", nproc=1)
    assert first.returncode == 0, first.stderr[-3000:]
    c = client(data)
    run_id = c.get_model_version_by_alias("resume", "candidate").run_id
    second = train(data, "resume", "--resume", nproc=1)
    assert second.returncode == 0, second.stderr[-3000:]
    assert c.get_model_version_by_alias("resume", "candidate").run_id == run_id
    steps = sorted(m.step for m in c.get_metric_history(run_id, "loss"))
    assert steps == list(range(24))  # every step once: 0-11, then 12-23 after the resume
    payload = torch.load(data / "resume" / "checkpoints" / "last.pt", weights_only=True)
    assert payload["step"] == 24


def test_unreachable_tracking_server_fails_before_training(data, tmp_path):
    env = {
        **os.environ,
        "MLFLOW_TRACKING_URI": "http://127.0.0.1:9",  # nothing listens on the discard port
        "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "0",
        "MLFLOW_HTTP_REQUEST_TIMEOUT": "5",
    }
    script = Path(__file__).parents[2] / "pipelines" / "train.py"
    out = subprocess.run(
        [
            sys.executable,
            str(script),
            "--config",
            str(write_config(data, "unreachable")),
            f"out_dir={tmp_path}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert out.returncode == 2, out.stderr[-2000:]
    assert "unreachable" in out.stderr and "127.0.0.1:9" in out.stderr
    assert not (tmp_path / "checkpoints").exists()


def test_missing_shards_or_a_bad_key_are_refused_in_one_line_before_torchrun(tmp_path, capsys):
    from pipelines.cli import main

    empty = tmp_path / "val"
    empty.mkdir()
    cases = {
        f"train_shards={tmp_path / 'nowhere'}": "nowhere': no such folder",
        f"train_shards={empty}": "holds no shard-*.tar",
        "stepz=3": "stepz",
    }
    for override, why in cases.items():
        assert main(["train", override, f"out_dir={tmp_path / 'out'}"]) == 2
        err = capsys.readouterr().err
        assert err.startswith("rocnet train: error:") and why in err, err
        assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (tmp_path / "out").exists()  # no process was started


def test_models_list_and_promote(data):
    if not (data / "ddp" / "checkpoints" / "last.pt").exists():
        assert train(data, "ddp", "steps=4", nproc=1).returncode == 0
    env = {**os.environ, "MLFLOW_TRACKING_URI": f"sqlite:///{data / 'mlruns.db'}"}

    def models(*args):
        return subprocess.run(
            [sys.executable, "-m", "pipelines.cli", "models", *args],
            capture_output=True,
            text=True,
            timeout=120,
            env=env,
        )

    listed = models("list", "ddp")
    assert listed.returncode == 0 and "@candidate" in listed.stdout
    promoted = models("promote", "ddp", "1", "--alias", "champion")
    assert promoted.returncode == 0, promoted.stderr
    assert int(client(data).get_model_version_by_alias("ddp", "champion").version) == 1
    missing = models("promote", "ddp", "7")
    assert missing.returncode == 2 and "no version 7" in missing.stderr and "[1]" in missing.stderr


class Server:
    """A real `mlflow server` on 127.0.0.1 that a test can stop and start again."""

    def __init__(self, root: Path):
        import socket

        with socket.socket() as s:
            s.bind(("127.0.0.1", 0))
            self.port = s.getsockname()[1]
        self.root, self.proc = root, None
        self.url = f"http://127.0.0.1:{self.port}"

    def start(self) -> None:
        import time
        import urllib.request

        self.proc = subprocess.Popen(
            [
                sys.executable,
                "-m",
                "mlflow",
                "server",
                "--host",
                "127.0.0.1",
                "--port",
                str(self.port),
                "--backend-store-uri",
                f"sqlite:///{self.root / 'server.db'}",
                "--artifacts-destination",
                str(self.root / "artifacts"),
                "--workers",
                "1",
            ],
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
            env={**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true"},
        )
        for _ in range(240):
            try:
                with urllib.request.urlopen(f"{self.url}/health", timeout=1) as r:
                    if r.status == 200:
                        return
            except OSError:
                time.sleep(0.25)
        raise RuntimeError("mlflow server did not start")

    def stop(self) -> None:
        if self.proc is not None:
            self.proc.terminate()
            self.proc.wait(timeout=30)
            self.proc = None


@pytest.fixture
def server(tmp_path):
    srv = Server(tmp_path)
    srv.start()
    yield srv
    srv.stop()


@pytest.fixture
def mlflow_server(server):
    return server.url


def test_losing_the_tracking_server_mid_run_loses_no_metric(data, server, monkeypatch):
    import time

    monkeypatch.setenv("MLFLOW_TRACKING_URI", server.url)
    path = write_config(data, "outage", steps=30, log_every=2, val_every=0, checkpoint_every=0)
    env = {
        **os.environ,
        "MLFLOW_DISABLE_TELEMETRY": "true",
        "MLFLOW_HTTP_REQUEST_MAX_RETRIES": "0",
        "MLFLOW_HTTP_REQUEST_TIMEOUT": "2",
    }
    proc = subprocess.Popen(
        [sys.executable, "-m", "pipelines.cli", "train", "--config", str(path)],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        env=env,
    )
    mlflow.set_tracking_uri(server.url)
    c = mlflow.MlflowClient()
    deadline = time.time() + 300
    while time.time() < deadline:  # wait until training has logged something
        runs = c.search_runs([e.experiment_id for e in c.search_experiments()])
        if runs and c.get_metric_history(runs[0].info.run_id, "loss"):
            break
        time.sleep(0.5)
    run_id = runs[0].info.run_id
    server.stop()
    time.sleep(8)  # training goes on while the server is down
    assert proc.poll() is None
    server.start()
    _, err = proc.communicate(timeout=600)
    assert proc.returncode == 0, err[-3000:]
    assert "MLflow unavailable" in err  # it noticed the outage
    steps = sorted(m.step for m in c.get_metric_history(run_id, "loss"))
    assert steps == list(range(30))  # every step arrived, once


def test_training_against_a_tracking_server(data, mlflow_server, monkeypatch):
    monkeypatch.setenv("MLFLOW_TRACKING_URI", mlflow_server)
    path = write_config(data, "served", steps=6, val_every=0, checkpoint_every=3)
    out = subprocess.run(
        [sys.executable, "-m", "pipelines.cli", "train", "--config", str(path)],
        capture_output=True,
        text=True,
        timeout=600,
        env={**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true"},
    )
    assert out.returncode == 0, out.stderr[-3000:]
    mlflow.set_tracking_uri(mlflow_server)
    c = mlflow.MlflowClient()
    version = c.get_model_version_by_alias("served", "candidate")
    assert len(c.get_metric_history(version.run_id, "loss")) == 6
    model = mlflow.pyfunc.load_model("models:/served@candidate")
    pair = make_pair(make_shape(4, 0).points, "clean", np.random.default_rng(5))
    assert model.predict({"src": pair.src, "tgt": pair.tgt})["transform"].shape == (4, 4)


def test_ray_train_runs_the_same_loop_on_two_ray_workers(data):
    """`rocnet train --ray --nproc 2`: Ray Train's TorchTrainer, a local Ray, the same loop."""
    out = train(data, "raytrain", "--ray", "steps=6", "val_every=0", timeout=900)
    assert out.returncode == 0, (out.stdout + out.stderr)[-4000:]
    folder = data / "raytrain" / "ranks"
    ranks = [json.loads((folder / f"rank-{r}.json").read_text()) for r in (0, 1)]
    assert ranks[0]["param_checksum"] == ranks[1]["param_checksum"]  # one DDP group of 2
    assert ranks[0]["steps"] == ranks[1]["steps"] == 6
    c = client(data)
    run = c.get_run(c.get_model_version_by_alias("raytrain", "candidate").run_id)
    assert run.data.tags["world_size"] == "2"
    assert len(c.get_metric_history(run.info.run_id, "loss")) == 6


def test_training_streams_pipe_urls(data, tmp_path):
    """Shards given as `pipe:` URLs in a list file (how object stores are read: `pipe:aws s3 cp
    ... -`, here `pipe:cat`) train as local files do."""
    urls = tmp_path / "urls.txt"
    urls.write_text("".join(f"pipe:cat {p}\n" for p in sorted((data / "train").glob("*.tar"))))
    out = train(data, "piped", f"train_shards={urls}", "steps=4", "val_every=0", nproc=1)
    assert out.returncode == 0, out.stderr[-3000:]
    rank = json.loads((data / "piped" / "ranks" / "rank-0.json").read_text())
    assert rank["steps"] == 4 and rank["bad_samples"] == 0 and rank["bad_shards"] == 0


SECRETS = {
    "AWS_SECRET_ACCESS_KEY": "wJalrXUtnFEMI-K7MDENG-bPxRfiCYEXAMPLEKEY",
    "RAY_AUTH_TOKEN": "ray-token-3f9a1c0d5e7b2a4c6e8f0a1b",
    "MLFLOW_TRACKING_PASSWORD": "hunter2-correct-horse-battery",
    "HF_TOKEN": "hf_abcdefghijklmnopqrstuvwxyz0123",
}


def test_no_secret_from_the_environment_reaches_the_run(data, tmp_path):
    """Secrets in the environment of a training run appear in none of its params, tags,
    metrics names or text artifacts."""
    out = train(data, "secrets", "steps=2", "val_every=0", nproc=1, env=SECRETS)
    assert out.returncode == 0, out.stderr[-3000:]
    c = client(data)
    run = c.get_run(c.get_model_version_by_alias("secrets", "candidate").run_id)
    texts = [
        json.dumps(run.data.params),
        json.dumps(run.data.tags),
        json.dumps(run.data.metrics),
        out.stdout,
        out.stderr,
    ]
    local = Path(mlflow.artifacts.download_artifacts(run_id=run.info.run_id, dst_path=tmp_path))
    for f in local.rglob("*"):
        if f.is_file() and f.suffix in (".yaml", ".json", ".txt", ".py", ".MLmodel", ""):
            texts.append(f.read_text(errors="replace"))
    for name, value in SECRETS.items():
        assert not any(value in t for t in texts), f"{name} leaked"


def test_a_killed_rank_is_restarted_and_resumes_the_same_run_with_the_same_losses(data, tmp_path):
    """SIGKILL rank 1 at step 10, after the step-6 checkpoint and after rank 0 sent the metrics
    of steps 0-9; torchrun restarts the workers (--max-restarts), they resume from the
    checkpoint in the same MLflow run, which holds every step once, and the losses of steps
    6-11 match an uninterrupted run with the same seed, targets turned, half the pairs posed
    as later passes and every pair seen in a turned frame alike (turn_deg, later_pass_share,
    frame_deg)."""
    common = (
        "steps=12",
        "checkpoint_every=6",
        "val_every=0",
        "turn_deg=60",
        "later_pass_share=0.5",
        "frame_deg=180",
    )
    straight = train(data, "straight", *common)
    assert straight.returncode == 0, straight.stderr[-3000:]
    # Three restarts, as cluster/slurm/train.sbatch allows: on one host a restarted gloo group
    # can fail to connect once (a peer's port not yet listening), which costs one restart.
    killed = train(
        data,
        "killed",
        *common,
        "--max-restarts",
        "3",
        env={"ROCNET_TRAIN_KILL_AT": f"{tmp_path}:10:1"},
    )
    assert killed.returncode == 0, killed.stderr[-3000:]
    assert (tmp_path / "killed").exists()  # the rank did die
    c = client(data)

    def losses(name):
        run_id = c.get_model_version_by_alias(name, "candidate").run_id
        history = c.get_metric_history(run_id, "loss")
        return run_id, {m.step: m.value for m in history}, [m.step for m in history]

    _, ref, _ = losses("straight")
    run_id, got, steps = losses("killed")
    assert sorted(steps) == list(range(12))  # one run, every step once
    runs = c.search_runs([c.get_run(run_id).info.experiment_id], "params.model_name = 'killed'")
    assert [r.info.run_id for r in runs] == [run_id]  # the restart did not open a second run
    np.testing.assert_allclose(
        [got[s] for s in range(6, 12)], [ref[s] for s in range(6, 12)], rtol=1e-4
    )


def processes_naming(word: str) -> list[int]:
    """The pids whose command line holds ``word``."""
    pids = []
    for proc in Path("/proc").iterdir():
        try:
            if proc.name.isdigit() and word.encode() in (proc / "cmdline").read_bytes():
                pids.append(int(proc.name))
        except OSError:  # gone meanwhile
            pass
    return pids


def test_stopping_the_launcher_stops_torchrun_and_its_workers(data):
    """SIGTERM to `rocnet train` alone, as `kill`, Slurm or Kubernetes stop a launcher, reaches
    torchrun and both ranks: none goes on training without a parent, and the checkpoint
    already written still loads."""
    path = write_config(data, "stopped", steps=100_000, checkpoint_every=2, val_every=0)
    ckpt = data / "stopped" / "checkpoints" / "last.pt"
    cmd, env = launch_args(path)
    with open(data / "stopped.log", "w") as log:
        launcher = subprocess.Popen(cmd, stdout=log, stderr=log, env=env, cwd=data)
    try:
        deadline = time.monotonic() + 180
        while not ckpt.exists() and launcher.poll() is None and time.monotonic() < deadline:
            time.sleep(0.5)
        assert ckpt.exists(), (data / "stopped.log").read_text()[-3000:]
        assert len(processes_naming(str(path))) >= 4  # launcher, torchrun, two ranks
        launcher.send_signal(signal.SIGTERM)
        assert launcher.wait(timeout=60) != 0
        deadline = time.monotonic() + 60
        while processes_naming(str(path)) and time.monotonic() < deadline:
            time.sleep(0.5)
        assert processes_naming(str(path)) == []
    finally:
        for pid in processes_naming(str(path)):
            os.kill(pid, signal.SIGKILL)
    assert torch.load(ckpt, weights_only=True, map_location="cpu")["step"] >= 2


def test_a_group_that_cannot_form_fails_within_its_timeout(data, tmp_path):
    """Rank 0 of a two-rank group whose rank 1 never comes fails after ROCNET_DIST_TIMEOUT
    seconds with one line naming the variable, instead of waiting out gloo's 30 minutes."""
    path = write_config(data, "lonely", steps=2)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {
        **os.environ,
        "RANK": "0",
        "LOCAL_RANK": "0",
        "WORLD_SIZE": "2",
        "MASTER_ADDR": "127.0.0.1",
        "MASTER_PORT": str(port),
        "ROCNET_DIST_TIMEOUT": "5",
        "MLFLOW_DISABLE_TELEMETRY": "true",
    }
    script = Path(__file__).resolve().parents[2] / "pipelines" / "train.py"
    t0 = time.monotonic()
    r = subprocess.run(
        [sys.executable, str(script), "--config", str(path)],
        capture_output=True,
        text=True,
        timeout=120,
        env=env,
        cwd=tmp_path,
    )
    elapsed = time.monotonic() - t0
    assert r.returncode == 1, r.stderr[-2000:]
    last = r.stderr.strip().splitlines()[-1]
    assert last.startswith("train: failed: rank 0: the process group of 2 ranks did not form")
    assert "within 5 s (ROCNET_DIST_TIMEOUT)" in last
    assert elapsed < 60  # the 5 s bound plus start-up, not gloo's 30 minutes
    assert not (data / "lonely").exists()  # nothing written


def test_fine_tuning_starts_from_the_given_weights_and_refuses_weights_that_do_not_fit(data):
    from pipelines.train import TrainConfig
    from pipelines.train import train as train_in_process
    from rocnet.config import load_config
    from rocnet.model import RoCNet, save_checkpoint

    torch.manual_seed(5)
    start = RoCNet(ModelConfig(**TINY_MODEL))
    save_checkpoint(data / "start.pt", start)
    # lr 0: the run must end exactly where it started, so it started from those weights.
    path = write_config(
        data,
        "tuned",
        steps=2,
        lr=0.0,
        val_every=0,
        register=False,
        init_from=str(data / "start.pt"),
    )
    assert train_in_process(load_config(TrainConfig, path)) == 0
    end = RoCNet.from_checkpoint(data / "tuned" / "checkpoints" / "last.pt")
    for k, v in start.state_dict().items():
        assert torch.equal(v, end.state_dict()[k]), k
    other = RoCNet(ModelConfig(**{**TINY_MODEL, "dim": 64}))
    save_checkpoint(data / "other.pt", other)
    bad = write_config(data, "misfit", steps=2, init_from=str(data / "other.pt"), register=False)
    with pytest.raises(ValueError, match="other.pt: its weights do not fit"):
        train_in_process(load_config(TrainConfig, bad))


def test_two_launchers_rendezvous_like_two_nodes(data):
    """What cluster/README.md has a user try first: one torchrun per node (here two on
    localhost), --nnodes=2 --nproc-per-node=1, a c10d rendezvous. They train as one group: equal
    parameters at the end, and one MLflow run with every step once."""
    path = write_config(data, "nodes", steps=12)
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "MLFLOW_DISABLE_TELEMETRY": "true", "OMP_NUM_THREADS": "1"}
    env.pop("MLFLOW_TRACKING_URI", None)
    cmd = [
        sys.executable,
        "-m",
        "torch.distributed.run",
        "--nnodes=2",
        "--nproc-per-node=1",
        "--rdzv-backend=c10d",
        f"--rdzv-endpoint=127.0.0.1:{port}",
        "--rdzv-id=rocnet-test",
        "-m",
        "pipelines.train",
        "--config",
        str(path),
    ]
    launchers = [
        subprocess.Popen(
            cmd, cwd=data, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True
        )
        for _ in range(2)
    ]
    outs = [p.communicate(timeout=300) for p in launchers]
    for p, (_, err) in zip(launchers, outs, strict=True):
        assert p.returncode == 0, err[-3000:]
    ranks = [json.loads((data / "nodes" / "ranks" / f"rank-{r}.json").read_text()) for r in (0, 1)]
    assert ranks[0]["param_checksum"] == ranks[1]["param_checksum"]
    c = client(data)
    runs = c.search_runs(
        [c.get_experiment_by_name("rocnet").experiment_id], "params.model_name = 'nodes'"
    )
    assert len(runs) == 1
    steps = sorted(m.step for m in c.get_metric_history(runs[0].info.run_id, "loss"))
    assert steps == list(range(12))


@pytest.mark.parametrize("scale", [0.0, 1.0])
def test_the_fpfh_input_trains_at_its_own_rate_from_an_xyz_checkpoint(data, scale):
    """``model.local_features: fpfh`` fine-tuned from an xyz checkpoint: the FPFH MLP's last
    layer starts at zero and moves only where ``local_lr_scale`` lets it, while the network
    it joins trains at the base rate either way."""
    from pipelines.train import TrainConfig
    from pipelines.train import train as train_in_process
    from rocnet.config import load_config
    from rocnet.model import RoCNet, save_checkpoint

    torch.manual_seed(6)
    start = RoCNet(ModelConfig(**TINY_MODEL))
    save_checkpoint(data / "xyz-start.pt", start)
    name = f"fpfh-{scale:g}"
    path = write_config(
        data,
        name,
        model={**TINY_MODEL, "local_features": "fpfh"},
        steps=3,
        val_every=0,
        register=False,
        init_from=str(data / "xyz-start.pt"),
        local_lr_scale=scale,
    )
    assert train_in_process(load_config(TrainConfig, path)) == 0
    end = RoCNet.from_checkpoint(data / name / "checkpoints" / "last.pt").state_dict()
    moved = end["local.mlp.2.weight"].abs().sum().item()
    assert (moved > 0) == (scale > 0), moved
    key = "final_proj.weight"
    assert not torch.equal(end[key], start.state_dict()[key])
