"""Every deployment file parses, the Ray cluster config passes Ray's own validator, and the
defaults stay safe (servers on 127.0.0.1, no secrets in the files)."""

import functools
import re
import subprocess
from pathlib import Path

import pytest
import yaml

CLUSTER = Path(__file__).resolve().parents[2] / "cluster"
YAMLS = sorted(CLUSTER.rglob("*.yaml"))


def test_there_are_deployment_files_for_each_target():
    names = {p.relative_to(CLUSTER).as_posix() for p in CLUSTER.rglob("*") if p.is_file()}
    assert {"slurm/train.sbatch", "k8s/pytorchjob.yaml", "k8s/raycluster.yaml",
            "k8s/rayjob-datagen.yaml", "k8s/rayjob-evaluate.yaml", "ray/cluster.yaml",
            "mlflow/server.sh"} <= names  # fmt: skip


@pytest.mark.parametrize("path", YAMLS, ids=lambda p: p.name)
def test_yaml_parses(path):
    docs = list(yaml.safe_load_all(path.read_text()))
    assert docs and all(isinstance(d, dict) for d in docs)


def test_kubernetes_kinds():
    kinds = {yaml.safe_load(p.read_text())["kind"] for p in (CLUSTER / "k8s").glob("*.yaml")}
    assert kinds == {"PyTorchJob", "RayCluster", "RayJob"}


def test_ray_cluster_config_passes_rays_validator():
    from ray.autoscaler._private.util import prepare_config, validate_config

    config = yaml.safe_load((CLUSTER / "ray" / "cluster.yaml").read_text())
    validate_config(prepare_config(config))
    config["max_workers"] = "many"
    with pytest.raises(Exception, match="many"):
        validate_config(prepare_config(config))


def test_shell_scripts_parse_and_bind_locally_by_default():
    for script in (CLUSTER / "slurm" / "train.sbatch", CLUSTER / "mlflow" / "server.sh"):
        assert subprocess.run(["bash", "-n", str(script)]).returncode == 0
    assert '--host "${MLFLOW_HOST:-127.0.0.1}"' in (CLUSTER / "mlflow" / "server.sh").read_text()
    for p in YAMLS:
        text = p.read_text()
        assert "0.0.0.0" not in text, p
        assert not re.search(r"(?i)(token|password|secret)\s*:\s*['\"]?[A-Za-z0-9+/]{16,}", text), p


def _serve(tmp_path, **env):
    """Start cluster/mlflow/server.sh as written on a free port; -> (process, port)."""
    import os
    import socket
    import sys
    import time
    import urllib.request

    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    env = {**os.environ, "MLFLOW_PORT": str(port), "MLFLOW_WORKERS": "1",
           "MLFLOW_BACKEND": f"sqlite:///{tmp_path / 'mlflow.db'}",
           "MLFLOW_ARTIFACTS": str(tmp_path / "artifacts"),
           "PATH": f"{Path(sys.executable).parent}:{os.environ['PATH']}", **env}  # fmt: skip
    tmp_path.mkdir(parents=True, exist_ok=True)
    proc = subprocess.Popen(["bash", str(CLUSTER / "mlflow" / "server.sh")], cwd=tmp_path, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    deadline = time.time() + 120
    while time.time() < deadline:
        try:
            urllib.request.urlopen(f"http://127.0.0.1:{port}/health", timeout=2)
            return proc, port
        except OSError:
            assert proc.poll() is None, "server.sh exited"
            time.sleep(0.5)
    _stop(proc)
    raise AssertionError("server.sh did not come up")


def _stop(proc) -> None:
    """The server and its workers: the whole process group."""
    import os
    import signal

    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()


@pytest.mark.slow
def test_the_mlflow_server_script_serves_a_client_of_its_own_address(tmp_path):
    """The REST API, not just /health, through http://127.0.0.1:PORT as the script binds it; and
    MLFLOW_ALLOWED_HOSTS, when set, is what the server accepts (other Host headers get 403)."""
    import mlflow

    proc, port = _serve(tmp_path / "a")
    try:
        client = mlflow.MlflowClient(tracking_uri=f"http://127.0.0.1:{port}")
        client.create_experiment("reached")
        assert "reached" in [e.name for e in client.search_experiments()]
    finally:
        _stop(proc)
    proc, port = _serve(tmp_path / "b", MLFLOW_ALLOWED_HOSTS="mlflow.example")
    try:
        client = mlflow.MlflowClient(tracking_uri=f"http://127.0.0.1:{port}")
        with pytest.raises(mlflow.exceptions.MlflowException, match="403"):
            client.search_experiments()
    finally:
        _stop(proc)


CRDS = Path(__file__).resolve().parents[3] / "shared" / "k8s-crds"
A_FIELD = {"PyTorchJob": "pytorchReplicaSpecs", "RayJob": "rayClusterSpec",
           "RayCluster": "workerGroupSpecs"}  # fmt: skip


@functools.cache
def crd_schemas() -> dict:
    """(apiVersion, kind) -> openAPIV3Schema, from the CRD files (parsed once: 3 MB of YAML)."""
    schemas = {}
    for crd_file in CRDS.glob("*.yaml"):
        for crd in yaml.load_all(crd_file.read_text(), Loader=getattr(yaml, "CSafeLoader", None)
                                 or yaml.SafeLoader):  # fmt: skip
            if crd and crd.get("kind") == "CustomResourceDefinition":
                for v in crd["spec"]["versions"]:
                    key = (f"{crd['spec']['group']}/{v['name']}", crd["spec"]["names"]["kind"])
                    schemas[key] = v["schema"]["openAPIV3Schema"]
    return schemas


@pytest.mark.skipif(not CRDS.is_dir(), reason="../shared/k8s-crds is absent")
@pytest.mark.parametrize("path", sorted((CLUSTER / "k8s").glob("*.yaml")), ids=lambda p: p.name)
def test_kubernetes_manifests_validate_against_the_operators_crds(path):
    """Each manifest against the openAPIV3Schema of its apiVersion and kind, from the CRDs that
    KubeRay and the Kubeflow Training Operator publish (copied unchanged in ../shared)."""
    import jsonschema

    doc = yaml.safe_load(path.read_text())
    validator = jsonschema.Draft7Validator(crd_schemas()[(doc["apiVersion"], doc["kind"])])
    errors = [f"{'/'.join(map(str, e.path))}: {e.message}" for e in validator.iter_errors(doc)]
    assert not errors, errors
    doc["spec"][A_FIELD[doc["kind"]]] = 3  # the check can fail: a wrong type is caught
    assert list(validator.iter_errors(doc))
