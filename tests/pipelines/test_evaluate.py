"""The evaluator through real components: a local Ray with 2 actors, MLflow on sqlite, Open3D,
the registry; and the downstream paths (pyfunc in a fresh process, `rocnet register`)."""

import csv
import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import mlflow
import numpy as np
import pytest
import ray
import torch
from scipy.spatial.transform import Rotation

from datagen.pairs import ProtocolParams, make_pair
from datagen.shapes import make_shape
from datagen.shards import pair_sample, write_shard
from datagen.sources import SourceConfig, SourceShape
from pipelines.eval_pairs import generated_pairs
from pipelines.eval_pairs import test_pairs as pairs_to_score  # not a test
from pipelines.evaluate import EvalConfig, evaluate
from pipelines.faults import EVAL_KILL_AT
from pipelines.promotion import decide_promotion
from rocnet import RoCNet
from rocnet.baselines import BASELINES, classical_register
from rocnet.config import load_config
from rocnet.evaluation import (
    EvalPair,
    aggregate,
    evaluate_pair,
    recall_by_overlap,
    recall_by_rotation,
)
from rocnet.geometry import apply_transform, make_transform
from rocnet.io import write_points
from rocnet.model import save_checkpoint
from rocnet.registry import log_and_register, resolve, use_experiment
from rocnet.report import binned_table, write_report
from tests.helpers import TINY, write_scan_set

# Slow: a real local Ray with evaluator actors and MLflow runs.
# `pytest -m 'not slow'` skips them for a quick loop.
pytestmark = pytest.mark.slow

SMALL = ProtocolParams(num_points=256, partial_points=192)


@pytest.fixture(scope="module")
def registry(tmp_path_factory, overfit):
    """A sqlite registry with `tiny` v1 (random weights, @champion) and v2 (the session's
    overfitted model, @candidate), and a local Ray with 2 CPUs for the module."""
    root = tmp_path_factory.mktemp("evaluate")
    uri = f"sqlite:///{root / 'mlruns.db'}"
    old = os.environ.get("MLFLOW_TRACKING_URI")
    os.environ["MLFLOW_TRACKING_URI"] = uri
    mlflow.set_tracking_uri(uri)
    use_experiment("t", uri)  # artifacts beside the store, not ./mlruns in the working directory
    for name, model, alias in (
        ("random", RoCNet(TINY), "champion"),
        ("overfit", overfit.model, "candidate"),
    ):
        ckpt = root / f"{name}.pt"
        save_checkpoint(ckpt, model)
        with mlflow.start_run():
            log_and_register(ckpt, "tiny", alias)
    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield root, uri
    ray.shutdown()
    if old is None:
        os.environ.pop("MLFLOW_TRACKING_URI", None)
    else:
        os.environ["MLFLOW_TRACKING_URI"] = old


def config(root: Path, name: str, **kw) -> EvalConfig:
    base = {
        "data": "clean,partial_noise",
        "pairs": 3,
        "params": SMALL,
        "workers": 2,
        "source": SourceConfig(count=4, seed=3),
        "out": str(root / name),
        "figures": 2,
        "tracking_uri": f"sqlite:///{root / 'mlruns.db'}",
    }
    return EvalConfig(**{**base, **kw})


def test_oracle_matches_give_zero_error():
    """Ground-truth matches through the same RANSAC and metrics: exactly zero error."""
    rng = np.random.default_rng(0)
    pairs = [make_pair(make_shape(i, 0).points, "partial", rng, SMALL) for i in range(3)]
    rows = []
    for i, p in enumerate(pairs):
        rows += evaluate_pair(
            EvalPair(str(i), "partial", p.src, p.tgt, p.transform, p.corr), ["oracle"]
        )
    m = aggregate(rows)["partial"]["oracle"]
    assert m["rmse_r"] < 1e-3 and m["rmse_t"] < 1e-5 and m["recall_1deg_0.01"] == 1.0
    assert m["failures"] == 0 and m["pairs"] == 3


def test_icp_on_identical_clouds_and_baselines_are_finite():
    points = make_shape(5, 1, 512).points
    r = classical_register(points, points, "icp")
    assert r.success and np.allclose(r.transform, np.eye(4), atol=1e-6)
    pair = make_pair(points, "partial_noise", np.random.default_rng(1), SMALL)
    for method in BASELINES:
        r = classical_register(pair.src, pair.tgt, method)
        assert np.all(np.isfinite(r.transform)), method
        assert np.allclose(r.transform[:3, :3] @ r.transform[:3, :3].T, np.eye(3), atol=1e-6)


def test_a_failed_pair_counts_as_identity_with_its_reason():
    src = np.zeros((40, 3))  # degenerate: every point the same
    pair = EvalPair("flat", "clean", src, src.copy(), np.eye(4), np.zeros((0, 2), int))
    pose = np.eye(4)
    pose[:3, 3] = [0.3, 0, 0]
    pair.pose = pose
    rows = evaluate_pair(pair, ["oracle"])
    assert not rows[0]["success"] and "fewer than 3" in rows[0]["reason"]
    assert rows[0]["trans_err"] == pytest.approx(0.3)  # identity, not dropped
    assert aggregate(rows)["clean"]["oracle"]["failures"] == 1


def test_the_rows_say_whose_pose_they_kept():
    """rocnet (register()'s default, with its FPFH fallback) beside rocnet_alone on one pair:
    an untrained network's one-pass pose is not reliable, the fallback's FPFH pose registers
    the pair, its row says so and how far FPFH's own matches support it, and both rows score
    the same network matches."""
    from datagen.sources import load_generated
    from rocnet.config import PoseConfig

    torch.manual_seed(0)
    untrained = RoCNet(TINY).eval()
    p = make_pair(
        load_generated(1, seed=11)[0][0].points, "partial_noise", np.random.default_rng(11)
    )
    pair = EvalPair("s11", "partial_noise", p.src, p.tgt, p.transform, p.corr)
    rows = evaluate_pair(
        pair, ["rocnet_alone", "rocnet"], {"rocnet": untrained}, PoseConfig(passes=1)
    )
    alone, helped = rows
    assert alone["pose_source"] == "rocnet" and not alone["reliable"] and alone["rot_err"] > 5
    assert helped["pose_source"] == "fpfh" and helped["reliable"] and helped["rot_err"] < 5
    assert helped["kc_inlier_ratio"] == alone["kc_inlier_ratio"]
    # the gate's share is recorded where the fallback ran, and passed the gate where it was kept
    assert alone["fallback_match_inliers"] is None
    assert helped["fallback_match_inliers"] >= PoseConfig().fallback_min_match_inliers


def test_recall_is_reported_by_the_true_rotation_of_the_pairs():
    """ICP from the identity reaches small turns only; the oracle every turn: the table by the
    true rotation shows where a method stops working."""
    points = make_shape(6, 0, 512).points
    rows = []
    for i, angle in enumerate((10.0, 20.0, 45.0, 120.0, 150.0)):
        rotation = Rotation.from_rotvec(np.radians(angle) * np.array([0.0, 1.0, 0.0]))
        pose = make_transform(rotation.as_matrix(), np.zeros(3))
        corr = np.stack([np.arange(len(points))] * 2, 1)
        pair = EvalPair(f"p{i}", "clean", points, apply_transform(points, pose), pose, corr)
        rows += evaluate_pair(pair, ["oracle", "icp"])
    assert [round(r["true_rot_deg"]) for r in rows[::2]] == [10, 20, 45, 120, 150]
    table = recall_by_rotation(rows)["clean"]
    assert table["oracle"] == {"[0, 30)": (1.0, 2), "[30, 60)": (1.0, 1), "[90, 180]": (1.0, 2)}
    assert table["icp"]["[0, 30)"] == (1.0, 2) and table["icp"]["[90, 180]"] == (0.0, 2)
    md = binned_table(table, " deg")
    assert "| method | [0, 30) deg | [30, 60) deg | [90, 180] deg |" in md
    assert "| icp | 1.00 (2) |" in md


def test_recall_is_reported_by_the_overlap_of_the_pairs(tmp_path):
    """Two views of one shape, each cut by a plane (x > -c and x < c): the evaluator records
    what they share under the true pose, and the report bins the recall by it."""
    points = make_shape(3, 0, 2048).points
    pose = make_transform(Rotation.from_rotvec([0.0, 0.3, 0.0]).as_matrix(), np.zeros(3))
    rows = []
    for i, c in enumerate((0.05, 0.3, 1.0)):
        src, tgt = points[points[:, 0] > -c], points[points[:, 0] < c]
        pair = EvalPair(f"p{i}", "cut", src, apply_transform(tgt, pose), pose, np.zeros((0, 2)))
        rows += evaluate_pair(pair, ["icp"])
    shared = [r["overlap"] for r in rows]
    assert shared[0] < 0.2 < shared[1] < 0.8 and shared[2] == 1.0  # c = 1: the whole shape
    # each cloud's share within |x| < c: the measure is the overlap of the cut, not its size
    inside = [np.mean(np.abs(points[points[:, 0] > -c, 0]) < c) for c in (0.05, 0.3)]
    assert shared[:2] == pytest.approx(inside, abs=0.05)
    table = recall_by_overlap(rows)["cut"]["icp"]
    assert [n for _, n in table.values()] == [1, 1, 1] and list(table)[-1] == "[0.8, 1]"
    write_report(tmp_path, rows, aggregate(rows), [], [])
    report = (tmp_path / "report.md").read_text()
    assert "## Recall (5deg, 0.05r) by overlap" in report
    with open(tmp_path / "pairs.csv") as f:
        assert [float(r["overlap"]) for r in csv.DictReader(f)] == pytest.approx(shared)


def test_two_ray_workers_evaluate_a_registered_model(registry):
    root, _ = registry
    cfg = config(
        root,
        "run",
        model="models:/tiny@candidate",
        methods=("rocnet", "icp", "fpfh_ransac", "oracle"),
    )
    result = evaluate(cfg, progress=False)
    assert result["model"].version == 2  # the alias was resolved to a version
    rows = result["rows"]
    assert len(rows) == 6 * 4 and len({r["pair"] for r in rows}) == 6
    table = result["table"]
    assert set(table) == {"clean", "partial_noise", "all"}
    assert table["clean"]["oracle"]["rmse_r"] < 1e-3  # the metric path, end to end
    for methods in table.values():
        for m in methods.values():
            assert all(np.isfinite(v) for v in m.values())
    assert "match_precision" in table["all"]["rocnet"]
    for m in table["all"].values():  # up to symmetry, a method can only be more often right
        assert m["recall_5deg_0.05r"] <= m["recall_5deg_0.05r_sym"]
    # The MLflow evaluation run, linked both ways to the version.
    client = mlflow.MlflowClient()
    run = client.get_run(result["run_id"])
    assert run.data.tags["model_name"] == "tiny" and run.data.tags["model_version"] == "2"
    assert client.get_model_version("tiny", "2").tags["eval_run_id"] == result["run_id"]
    assert "all/rocnet/rmse_r" in run.data.metrics
    logged = {a.path for a in client.list_artifacts(result["run_id"], "report")}
    assert {"report/report.md", "report/pairs.csv", "report/figures"} <= logged
    # The report files are well formed.
    out = root / "run"
    report = (out / "report.md").read_text()
    assert "| method | RMSE(R) | MAE(R) | RMSE(t) | MAE(t) |" in report
    assert "## clean" in report and "## partial_noise" in report
    assert "## Recall (5deg, 0.05r) by the true rotation" in report
    assert "then the refit on 4 candidates per point" in report  # the pose it was scored with
    assert "RoCNet in up to 3 network passes" in report
    with open(out / "pairs.csv") as f:
        lines = list(csv.DictReader(f))
    assert len(lines) == 24 and all(0 <= float(r["true_rot_deg"]) <= 180 for r in lines)
    assert {r["network_pass"] for r in lines if r["method"] == "rocnet"} <= {"1", "2", "3"}
    assert all(float(r["sym_rot_err"]) <= float(r["rot_err"]) for r in lines)
    assert "recall(5deg, 0.05r) up to symmetry" in report
    pngs = sorted((out / "figures").glob("*.png"))
    assert any(p.name.startswith("cdf_") for p in pngs)
    assert any(p.name.startswith("matches_") for p in pngs)
    assert any(p.name.startswith("registration_") for p in pngs)
    import matplotlib.image

    for p in pngs:
        assert matplotlib.image.imread(p).shape[2] in (3, 4), p


def test_a_killed_actor_loses_no_pair(registry, tmp_path, monkeypatch):
    root, _ = registry
    monkeypatch.setenv(EVAL_KILL_AT, f"{tmp_path}:2")  # an actor SIGKILLs itself at its 2nd pair
    cfg = config(
        root, "killed", model="models:/tiny/1", methods=("rocnet", "icp"), pairs=4, track=False
    )
    rows = evaluate(cfg, progress=False)["rows"]
    assert (tmp_path / "killed").exists()  # the kill happened
    keys = [(r["pair"], r["method"]) for r in rows]
    assert len(keys) == len(set(keys)) == 8 * 2  # every pair once per method


def test_promotion_is_decided_on_the_same_pairs(registry, overfit):
    """v2 (overfitted on one pair) against the @champion v1 (random weights), on that pair:
    v2 wins and becomes the champion; the reason is in the report. The networks' own poses
    are compared, without register()'s FPFH fallback."""
    root, _ = registry
    p = overfit.pair
    shape = SourceShape(p.src, "overfit")
    shards = root / "overfit-shards"
    shards.mkdir()
    write_shard(str(shards), "shard-000000.tar", [pair_sample(p, shape, TINY, "k0", 0)])
    cfg = config(
        root,
        "promote",
        model="models:/tiny@candidate",
        data=str(shards),
        methods=("rocnet",),
        promote=True,
        promote_metric="rot_err_median",
    )
    result = evaluate(cfg, progress=False)
    assert result["champion"] == 1 and "champion" in result["table"]["partial"]
    assert "recall_5deg_0.05r_sym" in result["table"]["partial"]["rocnet"]  # shape.npy read
    assert result["promoted"], result["why"]
    assert "rot_err_median" in result["why"] and "champion" in result["why"]
    assert int(mlflow.MlflowClient().get_model_version_by_alias("tiny", "champion").version) == 2
    report = (root / "promote" / "report.md").read_text()
    assert "promotion to @champion: yes" in report
    # the models are compared on their own poses: the default FPFH fallback did not run, not
    # even for the random champion, whose poses are all unreliable
    assert all(r["fallback_match_inliers"] is None for r in result["rows"])
    assert "RoCNet's pose alone" in report
    mlflow.MlflowClient().set_registered_model_alias("tiny", "champion", 1)  # restore


def test_decide_promotion_rules():
    table = {
        "all": {
            "rocnet": {"recall_5deg_0.05": 0.8, "rot_err_median": 2.0},
            "icp": {"recall_5deg_0.05": 0.3, "rot_err_median": 9.0},
            "fpfh_ransac": {"recall_5deg_0.05": 0.9, "rot_err_median": 1.0},
        }
    }
    ok, why = decide_promotion(table, "recall_5deg_0.05", has_champion=False)
    assert not ok and "fpfh_ransac" in why  # the best classical method wins here
    table["all"]["champion"] = {"recall_5deg_0.05": 0.7, "rot_err_median": 3.0}
    assert decide_promotion(table, "recall_5deg_0.05", has_champion=True)[0]
    assert decide_promotion(table, "rot_err_median", has_champion=True)[0]  # lower is better


def test_unknown_model_alias_or_version_is_a_clear_error(registry):
    with pytest.raises(ValueError, match=r"no alias @nope; aliases: @candidate -> v2"):
        resolve("models:/tiny@nope")
    with pytest.raises(ValueError, match=r"no version 9; versions: \[1, 2\]"):
        resolve("models:/tiny/9")
    with pytest.raises(ValueError, match=r"no registered model 'nope'; registered: \['tiny'\]"):
        resolve("models:/nope@champion")
    root, uri = registry
    env = {**os.environ, "MLFLOW_TRACKING_URI": uri}
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipelines.cli",
            "evaluate",
            "--model",
            "models:/tiny@nope",
            "--data",
            "clean",
            f"out={root / 'x'}",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
    )
    assert out.returncode == 2 and "@champion -> v1" in out.stderr
    assert len(out.stderr.strip().splitlines()) == 1


def test_downstream_use_in_fresh_processes(registry, tmp_path):
    """The registry path a downstream team uses: a pyfunc in a new interpreter, and the CLI."""
    root, uri = registry
    env = {**os.environ, "MLFLOW_TRACKING_URI": uri}
    pair = make_pair(make_shape(2, 4).points, "clean", np.random.default_rng(4), SMALL)
    np.save(tmp_path / "a.npy", pair.src)
    np.save(tmp_path / "b.npy", pair.tgt)
    code = (
        "import mlflow, numpy as np; m = mlflow.pyfunc.load_model('models:/tiny@champion'); "
        f"out = m.predict({{'src': np.load('{tmp_path}/a.npy'), "
        f"'tgt': np.load('{tmp_path}/b.npy')}}); print(out['transform'].shape)"
    )
    py = subprocess.run(
        [sys.executable, "-c", code],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=tmp_path,
    )
    assert py.returncode == 0 and "(4, 4)" in py.stdout, py.stderr[-2000:]
    write_points(tmp_path / "a.ply", pair.src)
    write_points(tmp_path / "b.ply", pair.tgt)
    cli = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipelines.cli",
            "register",
            str(tmp_path / "a.ply"),
            str(tmp_path / "b.ply"),
            "--model",
            "models:/tiny@champion",
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=tmp_path,
    )
    assert cli.returncode in (0, 1), cli.stderr[-2000:]  # 1: random weights may not register
    assert "tiny v1" in cli.stderr and '"transform"' in cli.stdout


def test_evaluate_config_rejects_unknown_methods(registry):
    root, _ = registry
    with pytest.raises(ValueError, match="unknown.*'sift'"):
        evaluate(dataclasses.replace(config(root, "bad"), methods=("sift",)), progress=False)


def test_cli_flags_and_trailing_overrides():
    from pipelines.cli import parse_args
    from pipelines.evaluate import cli_overrides

    def parse(*argv):
        return load_config(EvalConfig, None, cli_overrides(parse_args(["evaluate", *argv])))

    cfg = parse(
        "--model",
        "m.pt",
        "--source",
        "modelnet_resampled",
        "/d",
        "source.split=test",
        "pairs=7",
        "--methods",
        "rocnet",
        "icp",
        "workers=1",
    )
    assert cfg.source.kind == "modelnet_resampled" and cfg.source.path == "/d"
    assert cfg.source.split == "test" and cfg.pairs == 7 and cfg.workers == 1
    assert cfg.methods == ("rocnet", "icp") and cfg.model == "m.pt"
    with pytest.raises(ValueError, match="KIND"):
        parse("--source", "a", "b", "c")


def test_pairs_a_shape_cannot_make_are_skipped_and_reported_not_fatal():
    source = SourceConfig(kind="generated", count=2, seed=3, points=4096)
    cfg = EvalConfig(data="virtual_scan,partial_noise", pairs=2, source=source)
    pairs, manifest = generated_pairs(cfg)
    made = list(pairs)
    assert [p.protocol for p in made].count("partial_noise") == 2
    skipped = manifest["skipped_pairs"]
    assert len(made) + len(skipped) == 4
    assert all("virtual_scan" in name and "points" in why for name, why in skipped)


def test_frame_deg_evaluates_the_same_pairs_in_turned_frames():
    """`rocnet evaluate ... frame_deg=180`: each pair's clouds and whole object turned by one
    rotation, the true pose conjugated: every true match still true, the same relative
    rotation, src out of its shape's frame; out of range is refused before any pair is read."""
    from scipy.spatial import cKDTree

    base = EvalConfig(
        data="clean,partial", pairs=3, params=SMALL, source=SourceConfig(count=3, seed=3)
    )
    plain = list(pairs_to_score(base)[0])
    turned = list(pairs_to_score(dataclasses.replace(base, frame_deg=180))[0])
    assert [p.id for p in turned] == [p.id for p in plain]
    for a, b in zip(plain, turned, strict=True):
        assert b.meta["frame_deg"] == 180
        assert not np.allclose(a.src, b.src, atol=1e-3)
        for p in (a, b):
            rows, cols = p.corr.T
            moved = apply_transform(p.src[rows], p.pose)
            assert np.abs(moved - p.tgt[cols]).max() < 1e-4  # clean and partial: the same points
        near = [cKDTree(p.shape).query(p.src)[0] for p in (a, b)]  # the object moved with src
        np.testing.assert_allclose(near[1], near[0], atol=1e-5)
        angle = Rotation.from_matrix(a.pose[:3, :3]).magnitude()
        assert Rotation.from_matrix(b.pose[:3, :3]).magnitude() == pytest.approx(angle)
    with pytest.raises(ValueError, match="frame_deg must be in"):
        pairs_to_score(dataclasses.replace(base, frame_deg=-5))


def test_real_scans_of_a_new_object_are_paired_where_they_overlap(tmp_path):
    """`--data real --source scans FOLDER` on a scan set with its own .conf: each scan is paired
    with one that shares enough of the surface, with the overlap recorded; a scan that shares
    too little with every other (the opposite view) is skipped, and says why."""
    from pipelines.cli import parse_args
    from pipelines.evaluate import cli_overrides

    write_scan_set(tmp_path / "thing")
    argv = ["evaluate", "--data", "real", "--source", "scans", str(tmp_path / "thing"), "pairs=6"]
    cfg = load_config(EvalConfig, None, cli_overrides(parse_args(argv)))
    pairs, manifest = generated_pairs(cfg)
    made = list(pairs)
    # Pairs 0 to 5 start at views 0, 1, 2, 0, 1, 2; views 0 and 1 are each other's partner.
    assert [p.id for p in made] == ["real:view0:0", "real:view1:1", "real:view0:3", "real:view1:4"]
    assert [p.meta["partner"] for p in made] == ["view1", "view0", "view1", "view0"]
    assert all(p.meta["overlap"] >= cfg.params.min_overlap for p in made)
    skipped = manifest["skipped_pairs"]
    assert [name for name, _ in skipped] == ["real:view2:2", "real:view2:5"]
    assert all("view2: no other scan shares" in why for _, why in skipped)


def test_a_gpu_asked_of_a_cluster_without_one_is_a_clear_error(registry):
    from rocnet.config import PoseConfig

    if ray.cluster_resources().get("GPU", 0):
        pytest.skip("this Ray cluster has a GPU")
    root, _ = registry
    cfg = config(
        root,
        "gpu",
        model="models:/tiny@candidate",
        methods=("rocnet",),
        pose=PoseConfig(device="cuda"),
        track=False,
    )
    with pytest.raises(ValueError, match="pose.device=cuda: the Ray cluster has no GPU"):
        evaluate(cfg, progress=False)
