"""Hostile input, property-based (hypothesis): register() and the file readers either give a
valid result or raise the documented ValueError with a message; nothing else escapes."""

import subprocess
import sys

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from rocnet import RoCNet, register
from rocnet.io import MAX_POINTS_ENV, SUPPORTED, read_points, validate_cloud
from tests.helpers import TINY

MODEL = RoCNet(TINY).eval()
SETTINGS = settings(
    max_examples=40, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)


def _valid(result) -> None:
    t = result.transform
    assert t.shape == (4, 4) and np.all(np.isfinite(t))
    assert np.allclose(t[:3, :3] @ t[:3, :3].T, np.eye(3), atol=1e-5)
    assert isinstance(result.success, bool) and (result.success or result.reason)


def _cloud_strategy():
    n = st.integers(0, 40)
    floats = st.floats(allow_nan=True, allow_infinity=True, width=64)
    random = n.flatmap(lambda k: arrays(np.float64, (k, 3), elements=floats))
    special = st.sampled_from(["duplicates", "collinear", "coplanar", "huge", "tiny"])
    return st.one_of(random, st.tuples(special, st.integers(0, 64), st.integers(0, 2**31)))


def _make(spec) -> np.ndarray:
    if isinstance(spec, np.ndarray):
        return spec
    kind, n, seed = spec
    rng = np.random.default_rng(seed)
    x = rng.normal(size=(n, 3))
    if kind == "duplicates":
        return np.repeat(x[:2], max(n, 1), axis=0)[:n] if n else x
    if kind == "collinear":
        return rng.normal(size=(n, 1)) * np.array([[1.0, -2.0, 0.5]])
    if kind == "coplanar":
        x[:, 2] = 0.0
        return x
    if kind == "huge":
        return x * 1e14
    return x * 1e-9


@SETTINGS
@given(src=_cloud_strategy(), tgt=_cloud_strategy())
def test_register_gives_a_result_or_a_value_error(src, tgt):
    try:
        result = register(_make(src), _make(tgt), MODEL)
    except ValueError as e:
        assert str(e).startswith(("src", "tgt")), e  # names the argument
    else:
        _valid(result)


@pytest.mark.parametrize("dtype", [np.int64, np.float16, np.float32, np.uint8, bool])
def test_other_dtypes_are_accepted_or_refused_clearly(dtype):
    x = (np.random.default_rng(0).normal(size=(64, 3)) * 10).astype(dtype)
    try:
        _valid(register(x, x, MODEL))
    except ValueError as e:
        assert "src" in str(e) or "tgt" in str(e)


@pytest.mark.parametrize(
    "bad",
    [np.array([["a", "b", "c"]] * 8), np.ones((8, 3), complex), [[1, 2], [3]], {"x": 1}, None],
)
def test_non_numeric_input_is_a_value_error(bad):
    with pytest.raises(ValueError, match="src"):
        register(bad, np.zeros((8, 3)), MODEL)


@SETTINGS
@given(
    data=st.binary(min_size=1, max_size=4096),
    suffix=st.sampled_from(SUPPORTED),
    prefix=st.sampled_from([b"", b"ply\nformat ascii 1.0\n", b"OFF\n", b"# .PCD v0.7\n"]),
)
def test_random_bytes_under_any_supported_name(tmp_path_factory, data, suffix, prefix):
    path = tmp_path_factory.mktemp("bytes") / f"cloud{suffix}"
    path.write_bytes(prefix + data)
    try:
        points = read_points(path)
    except ValueError as e:
        assert str(path) in str(e)
    else:
        assert points.ndim == 2 and points.shape[1] == 3 and np.isfinite(points).all()


def test_a_cloud_over_the_input_budget_is_refused_naming_the_limit(monkeypatch, tmp_path):
    monkeypatch.setenv(MAX_POINTS_ENV, "1000")
    with pytest.raises(ValueError, match=r"1,000 .*ROCNET_MAX_POINTS"):
        validate_cloud(np.random.default_rng(0).normal(size=(5000, 3)), "src")
    big = tmp_path / "big.xyz"
    big.write_text("0.1 0.2 0.3\n" * 10_000)
    with pytest.raises(ValueError, match=r"input budget of 1,000 points"):
        read_points(big)


@pytest.mark.parametrize(
    "content, message",
    [
        (b"", "empty"),
        (b"ply\nformat ascii 1.0\nelement vertex 5\n", "end_header"),
        (b"\x93NUMPY garbage", "npy"),
        (b"OFF\n3 1 0\n0 0 0\n", "OFF"),
    ],
)
def test_the_cli_exits_2_with_one_line_for_hostile_files(tmp_path, content, message):
    suffix = {"empty": ".ply", "end_header": ".ply", "npy": ".npy", "OFF": ".off"}[message]
    bad = tmp_path / f"bad{suffix}"
    bad.write_bytes(content)
    good = tmp_path / "good.npy"
    np.save(good, np.random.default_rng(0).normal(size=(64, 3)))
    out = subprocess.run(
        [sys.executable, "-m", "pipelines.cli", "register", str(bad), str(good)],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert out.returncode == 2, out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and str(bad) in lines[0], out.stderr
