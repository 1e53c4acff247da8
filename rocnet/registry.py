"""The MLflow model registry: a pyfunc (``rocnet/mlflow_model.py``, logged from code, so nothing
is pickled) that carries a checkpoint (state_dict + config) and registers pairs, plus listing
versions and moving aliases. MLflow is imported only when used.

    model = mlflow.pyfunc.load_model("models:/rocnet@candidate")
    model.predict({"src": a, "tgt": b})  # -> {"transform": (4, 4), "matches": (K, 2), ...}
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

PIP_REQUIREMENTS = ("torch", "numpy", "scipy", "open3d", "mlflow")


def signature():
    from mlflow.models import ModelSignature
    from mlflow.types import Schema, TensorSpec

    f64 = np.dtype("float64")
    return ModelSignature(
        inputs=Schema([TensorSpec(f64, (-1, 3), "src"), TensorSpec(f64, (-1, 3), "tgt")]),
        outputs=Schema(
            [
                TensorSpec(f64, (4, 4), "transform"),
                TensorSpec(np.dtype("int64"), (-1, 2), "matches"),
                TensorSpec(np.dtype("float32"), (-1,), "scores"),
                TensorSpec(np.dtype("bool"), (1,), "success"),
            ]
        ),
    )


def pinned_requirements() -> list[str]:
    from importlib.metadata import version

    return [f"{name}=={version(name)}" for name in PIP_REQUIREMENTS]


def log_and_register(checkpoint: str | Path, name: str, alias: str = "candidate") -> int:
    """Log ``checkpoint`` as a pyfunc in the active run, register it, set ``alias``."""
    import mlflow

    info = mlflow.pyfunc.log_model(
        name="model",
        python_model=str(Path(__file__).with_name("mlflow_model.py")),  # model from code
        artifacts={"checkpoint": str(checkpoint)},
        signature=signature(),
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
        raise ValueError(f"model {name!r} has no version {version}; versions: "
                         f"{[r['version'] for r in known]}")  # fmt: skip
    mlflow.MlflowClient().set_registered_model_alias(name, alias, version)
