"""Every deployment file parses, the Ray cluster config passes Ray's own validator, and the
defaults stay safe (servers on 127.0.0.1, no secrets in the files)."""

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
