"""The registered pyfunc as a downstream team calls it: float32 (what a PLY gives), float64 and
nested lists, one pair or several rows; and what a user of the registry can inspect."""

import mlflow
import numpy as np
import open3d as o3d
import pandas as pd
import pytest
import torch

from datagen.pairs import make_pair
from datagen.sources import load_generated
from rocnet import register
from rocnet.metrics import pair_errors
from rocnet.registry import import_pretrained

pytestmark = pytest.mark.slow  # logs and loads a real MLflow model (about 20 s)


URI = "models:/rocnet-pretrained@pretrained"


@pytest.fixture(scope="module")
def store(tmp_path_factory):
    """A sqlite registry holding the shipped weights as rocnet-pretrained v1 @pretrained."""
    uri = f"sqlite:///{tmp_path_factory.mktemp('registry') / 'mlruns.db'}"
    mlflow.set_tracking_uri(uri)
    import_pretrained()
    return uri


@pytest.fixture
def registered(store):
    mlflow.set_tracking_uri(store)  # a test before may have pointed MLflow elsewhere
    return mlflow.pyfunc.load_model(URI)


def pair(seed):
    shape = load_generated(1, seed=seed)[0][0]
    return make_pair(shape.points, "partial_noise", np.random.default_rng(seed))


def test_predict_takes_float32_float64_and_nested_lists(registered):
    p = pair(11)
    inputs = {
        "float64": {"src": p.src, "tgt": p.tgt},
        "float32": {"src": p.src.astype(np.float32), "tgt": p.tgt.astype(np.float32)},
        "lists": {"src": p.src.tolist(), "tgt": p.tgt.tolist()},
    }
    transforms = {}
    for kind, x in inputs.items():
        out = registered.predict(x)
        assert out["transform"].shape == (4, 4), kind
        assert out["success"][0], kind
        rot, _ = pair_errors(out["transform"][None], p.transform[None])
        assert rot[0] < 5.0, (kind, rot)
        transforms[kind] = out["transform"]
    np.testing.assert_allclose(transforms["lists"], transforms["float64"], atol=1e-9)
    np.testing.assert_allclose(transforms["float32"], transforms["float64"], atol=1e-3)
    with pytest.raises(mlflow.exceptions.MlflowException, match="int64"):
        registered.predict({"src": (p.src * 100).astype(np.int64), "tgt": p.tgt})


def test_several_rows_are_several_pairs(registered):
    pairs = [pair(12), pair(13)]
    rows = pd.DataFrame([{"src": q.src, "tgt": q.tgt} for q in pairs])
    out = registered.predict(rows)
    assert len(out) == 2
    for q, o in zip(pairs, out, strict=True):  # each row is its own pair, in order
        np.testing.assert_allclose(o["transform"], register(q.src, q.tgt).transform, atol=1e-9)


def test_the_logged_model_says_what_it_takes_and_carries_its_code(registered):
    info = registered.metadata
    names = [c.name for c in info.get_input_schema().inputs]
    assert names == ["src", "tgt"]
    assert "array" in info.get_input_schema().to_json()
    local = mlflow.artifacts.download_artifacts(URI)
    example = mlflow.models.Model.load(local).load_input_example(local)
    assert np.asarray(example["src"]).shape[1] == 3
    assert (__import__("pathlib").Path(local) / "code" / "rocnet" / "registration.py").is_file()


def test_register_takes_open3d_clouds_and_torch_tensors():
    p = pair(14)
    ref = register(p.src, p.tgt).transform
    legacy = o3d.geometry.PointCloud(o3d.utility.Vector3dVector(p.src))
    tgt32 = p.tgt.astype(np.float32)
    tensor_api = o3d.t.geometry.PointCloud(o3d.core.Tensor(tgt32))
    got = register(legacy, tensor_api).transform
    # The same pose as the same values given as arrays (the tensor cloud holds float32).
    np.testing.assert_allclose(got, register(p.src, tgt32.astype(np.float64)).transform, atol=1e-9)
    assert np.abs(got - ref).max() < 0.01  # and float32 moves it by little
    got = register(torch.tensor(p.src, requires_grad=True), torch.tensor(p.tgt)).transform
    np.testing.assert_allclose(got, ref, atol=1e-9)


def test_the_registered_model_loads_in_a_fresh_venv_with_only_its_requirements(tmp_path):
    """What a downstream team does: a new virtual environment, ``pip install -r`` of the model's
    own requirements.txt, nothing else (no rocnet), then load and predict float32 clouds."""
    import subprocess
    import sys
    from pathlib import Path

    before = mlflow.get_tracking_uri()
    mlflow.set_tracking_uri(f"sqlite:///{tmp_path / 'mlruns.db'}")
    try:
        import_pretrained(name="fresh", alias="pretrained")
        local = mlflow.artifacts.download_artifacts("models:/fresh@pretrained", dst_path=tmp_path)
    finally:
        mlflow.set_tracking_uri(before)
    venv = tmp_path / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, timeout=120)
    python = str(venv / "bin" / "python")
    pip = subprocess.run(
        [
            python,
            "-m",
            "pip",
            "install",
            "-q",
            "--no-compile",
            "-r",
            str(Path(local) / "requirements.txt"),
        ],
        capture_output=True,
        text=True,
        timeout=900,
    )
    assert pip.returncode == 0, pip.stderr[-2000:]
    p = pair(11)
    np.save(tmp_path / "a.npy", p.src.astype(np.float32))
    np.save(tmp_path / "b.npy", p.tgt.astype(np.float32))
    script = (
        "import importlib.util, mlflow, numpy as np\n"
        "assert importlib.util.find_spec('rocnet') is None, 'rocnet is installed'\n"
        f"m = mlflow.pyfunc.load_model({local!r})\n"
        "out = m.predict({'src': np.load('a.npy'), 'tgt': np.load('b.npy')})\n"
        "np.save('transform.npy', out['transform'])\n"
    )
    env = {k: v for k, v in __import__("os").environ.items() if k != "PYTHONPATH"}
    run = subprocess.run(
        [python, "-c", script], capture_output=True, text=True, timeout=300, cwd=tmp_path, env=env
    )
    assert run.returncode == 0, run.stderr[-2000:]
    rot, _ = pair_errors(np.load(tmp_path / "transform.npy")[None], p.transform[None])
    assert rot[0] < 5.0


def test_the_device_is_a_model_config_setting(registered):
    on_cpu = mlflow.pyfunc.load_model(URI, model_config={"device": "cpu"})
    p = pair(11)
    out = on_cpu.predict({"src": p.src, "tgt": p.tgt})
    np.testing.assert_allclose(
        out["transform"], registered.predict({"src": p.src, "tgt": p.tgt})["transform"], atol=1e-9
    )
    assert 0 < out["fitness"][0] <= 1
    if not torch.cuda.is_available():
        on_gpu = mlflow.pyfunc.load_model(URI, model_config={"device": "cuda"})
        with pytest.raises(ValueError, match="CUDA"):
            on_gpu.predict({"src": p.src, "tgt": p.tgt})
