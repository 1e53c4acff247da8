"""The MLflow model registry: a pyfunc (``rocnet/mlflow_model.py``, logged from code, so nothing
is pickled) that carries a checkpoint (state_dict + config) and registers pairs, plus listing
versions and moving aliases. MLflow is imported inside the functions that use it, on purpose:
the light install (``pip install rocnet``) has no MLflow, and ``register()`` never needs it.

    model = mlflow.pyfunc.load_model("models:/rocnet@candidate")
    model.predict({"src": a, "tgt": b})  # float32/float64 arrays or nested lists
    # -> {"transform": (4, 4), "matches": (K, 2), "scores": (K,), "success": (1,)}
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import tempfile
from dataclasses import dataclass
from importlib.metadata import version as installed_version
from pathlib import Path

import numpy as np

from rocnet.model import load_checkpoint
from rocnet.pretrained import WEIGHTS, pretrained_path

# Where runs and models go when neither MLFLOW_TRACKING_URI nor a job's config says otherwise.
DEFAULT_TRACKING_URI = "sqlite:///runs/mlruns.db"
# What a registered model needs where it is loaded: MLflow's client side (mlflow-skinny, whose
# pyfunc imports pandas), not the tracking server's Flask, SQLAlchemy, pyarrow and scikit-learn
# that the full mlflow package pulls in. Pinned to the versions of the logging environment.
PIP_REQUIREMENTS = ("torch", "numpy", "scipy", "open3d", "mlflow-skinny", "pandas", "pyyaml")


def sqlite_file(uri: str) -> Path:
    """The database file of a ``sqlite:///`` tracking URI (relative paths from the working
    directory, as sqlite itself reads them)."""
    return Path(uri[len("sqlite:///") :]).resolve()


def use_experiment(name: str, uri: str) -> None:
    """Point MLflow at ``uri`` and at experiment ``name``, creating it. With a sqlite store its
    artifacts go beside the database (``mlartifacts/``): MLflow's own default is ``./mlruns`` in
    whatever directory the command ran from. An unreachable server is a ValueError naming it."""
    import mlflow

    mlflow.set_tracking_uri(uri)
    sqlite = uri.startswith("sqlite:///")
    artifacts = (sqlite_file(uri).parent / "mlartifacts").as_uri() if sqlite else None
    try:
        if mlflow.get_experiment_by_name(name) is None:
            mlflow.create_experiment(name, artifact_location=artifacts)
        mlflow.set_experiment(name)
    except Exception as e:  # noqa: BLE001 - any failure here means "cannot track"
        raise ValueError(
            f"MLflow tracking server {uri!r} is unreachable ({type(e).__name__})"
        ) from None


def signature():
    """Column-based, so that MLflow accepts float32 and float64 arrays and nested lists for
    ``src`` and ``tgt`` (an (N, 3) cloud each; float32 is upcast, integers are refused), one
    pair per row. A TensorSpec would demand one exact dtype."""
    from mlflow.models import ModelSignature
    from mlflow.types import ColSpec, DataType, Schema
    from mlflow.types.schema import Array

    cloud = Array(Array(DataType.double))
    return ModelSignature(
        inputs=Schema([ColSpec(cloud, "src"), ColSpec(cloud, "tgt")]),
        outputs=Schema(
            [
                ColSpec(Array(Array(DataType.double)), "transform"),
                ColSpec(Array(Array(DataType.long)), "matches"),
                ColSpec(Array(DataType.float), "scores"),
                ColSpec(DataType.boolean, "success"),
                ColSpec(DataType.double, "fitness"),
                ColSpec(DataType.double, "inlier_rmse"),
            ]
        ),
    )


def input_example() -> dict:
    """A small pair that the logged model registers when MLflow checks it: a ring of 64 points
    and the same ring turned by 10 degrees, float32 as a PLY file gives them."""
    angle = np.linspace(0, 2 * np.pi, 64, endpoint=False)
    src = np.stack([np.cos(angle), np.sin(angle), 0.3 * np.sin(3 * angle)], 1)
    c, s = np.cos(np.radians(10)), np.sin(np.radians(10))
    tgt = src @ np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]).T
    return {"src": src.astype(np.float32), "tgt": tgt.astype(np.float32)}


def default_tracking() -> None:
    """For a command line: the tracking URI from MLFLOW_TRACKING_URI, else the local store."""
    os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
    os.environ.setdefault("MLFLOW_TRACKING_URI", DEFAULT_TRACKING_URI)


def pinned_requirements() -> list[str]:
    return [f"{name}=={installed_version(name)}" for name in PIP_REQUIREMENTS]


def log_and_register(checkpoint: str | Path, name: str, alias: str = "candidate") -> int:
    """Log ``checkpoint`` as a pyfunc in the active run, register it, set ``alias``."""
    import mlflow

    info = mlflow.pyfunc.log_model(
        name="model",
        python_model=str(Path(__file__).with_name("mlflow_model.py")),  # model from code
        artifacts={"checkpoint": str(checkpoint)},
        code_paths=[str(Path(__file__).parent)],  # the rocnet package: self-contained
        signature=signature(),
        input_example=input_example(),
        model_config={"device": "auto"},  # load_model(uri, model_config={"device": "cpu"})
        pip_requirements=pinned_requirements(),
        registered_model_name=name,
    )
    version = int(info.registered_model_version)
    mlflow.MlflowClient().set_registered_model_alias(name, alias, version)
    return version


def list_versions(name: str | None = None) -> list[dict]:
    """[{name, version, aliases, run_id}] of every registered model (or of ``name``)."""
    import mlflow

    client = mlflow.MlflowClient()
    names = [name] if name else [m.name for m in client.search_registered_models()]
    rows = []
    for n in names:
        aliases = {}
        for a, v in client.get_registered_model(n).aliases.items():
            aliases.setdefault(int(v), []).append(a)
        for mv in client.search_model_versions(f"name='{n}'"):
            v = int(mv.version)
            rows.append(
                {"name": n, "version": v, "aliases": aliases.get(v, []), "run_id": mv.run_id}
            )
    return sorted(rows, key=lambda r: (r["name"], r["version"]))


def promote(name: str, version: int, alias: str = "champion") -> None:
    """Point ``alias`` of model ``name`` at ``version``; unknown names or versions are clear
    errors that list what exists."""
    import mlflow

    try:
        known = list_versions(name)
    except mlflow.exceptions.MlflowException:
        known = []
    if not known:
        raise ValueError(f"model {name!r} is not registered")
    if version not in [r["version"] for r in known]:
        raise ValueError(
            f"model {name!r} has no version {version}; versions: {[r['version'] for r in known]}"
        )
    mlflow.MlflowClient().set_registered_model_alias(name, alias, version)


@dataclass(frozen=True)
class ModelRef:
    """A model resolved to one concrete thing: a registry version or a checkpoint file."""

    uri: str  # as the user gave it
    checkpoint: str  # local path of the checkpoint
    name: str | None = None  # registry name and version; None for a plain checkpoint
    version: int | None = None

    @property
    def label(self) -> str:
        return f"{self.name} v{self.version}" if self.name else Path(self.checkpoint).name


_MODEL_URI = re.compile(r"^models:/(?P<name>[^/@]+)(?:@(?P<alias>[^/]+)|/(?P<version>\d+))$")


def resolve_version(uri: str) -> tuple[str, int]:
    """``models:/NAME@ALIAS`` or ``models:/NAME/VERSION`` -> (name, version). An unknown name,
    alias or version is a ValueError that lists what exists."""
    import mlflow

    m = _MODEL_URI.match(uri)
    if not m:
        raise ValueError(
            f"--model {uri!r}: expected models:/NAME@ALIAS, models:/NAME/VERSION "
            "or a checkpoint path"
        )
    name = m["name"]
    client = mlflow.MlflowClient()
    try:
        registered = client.get_registered_model(name)
    except mlflow.exceptions.MlflowException:
        known = sorted(r.name for r in client.search_registered_models())
        raise ValueError(
            f"--model {uri}: no registered model {name!r}; registered: {known or 'none'}"
        ) from None
    if m["alias"]:
        aliases = dict(registered.aliases)
        if m["alias"] not in aliases:
            listed = ", ".join(f"@{a} -> v{v}" for a, v in sorted(aliases.items())) or "none"
            raise ValueError(
                f"--model {uri}: {name!r} has no alias @{m['alias']}; aliases: {listed}"
            )
        return name, int(aliases[m["alias"]])
    versions = sorted(int(v.version) for v in client.search_model_versions(f"name='{name}'"))
    if int(m["version"]) not in versions:
        raise ValueError(
            f"--model {uri}: {name!r} has no version {m['version']}; versions: {versions}"
        )
    return name, int(m["version"])


def resolve(uri: str | Path, cache: str | Path | None = None) -> ModelRef:
    """A model URI or a checkpoint path -> a ModelRef with a local checkpoint. Registry
    versions are downloaded once into ``cache`` (default: a temporary folder)."""
    text = str(uri)
    if not text.startswith("models:/"):
        if not Path(text).is_file():
            raise ValueError(f"--model {text}: no such checkpoint file (or use models:/NAME@ALIAS)")
        return ModelRef(text, str(Path(text).resolve()))
    import mlflow

    name, version = resolve_version(text)
    registry = hashlib.sha256(mlflow.get_tracking_uri().encode()).hexdigest()[:8]
    folder = Path(cache or tempfile.mkdtemp(prefix="rocnet-model-"))
    dest = folder / f"{registry}-{name}-v{version}"  # versions are immutable: safe to reuse
    if not dest.is_dir():  # download beside it, then rename: no reader sees half a model
        folder.mkdir(parents=True, exist_ok=True)
        tmp = tempfile.mkdtemp(dir=folder, prefix=f".{dest.name}.")
        mlflow.artifacts.download_artifacts(f"models:/{name}/{version}", dst_path=tmp)
        try:
            os.replace(tmp, dest)
        except OSError:  # another process got there first
            shutil.rmtree(tmp, ignore_errors=True)
    found = sorted(dest.rglob("*.pt"))
    if not found:
        raise ValueError(f"--model {text}: version {version} holds no checkpoint artifact")
    return ModelRef(text, str(found[0]), name, version)


def import_pretrained(name: str = "rocnet-pretrained", alias: str = "pretrained") -> int:
    """Register the shipped weights (``rocnet/weights/``) as a new version of ``name`` with
    ``alias``, from an MLflow run that records where they came from."""
    import mlflow

    path = pretrained_path()
    payload = load_checkpoint(path)
    use_experiment("rocnet-pretrained", mlflow.get_tracking_uri())
    with mlflow.start_run(run_name="import-pretrained"):
        mlflow.set_tags(
            {
                "source": f"rocnet/weights/{WEIGHTS}",
                "model_card": "docs/model-card.md",
                "training_run_id": str(payload.get("mlflow_run_id", "")),
            }
        )
        mlflow.log_params({f"model.{k}": str(v) for k, v in payload["model_config"].items()})
        return log_and_register(path, name, alias)
