"""The pretrained weights shipped in the package (docs/model-card.md)."""

import os
import subprocess
import sys

import mlflow
import numpy as np
import pytest

from datagen.pairs import make_pair
from datagen.sources import load_generated
from rocnet import register
from rocnet.baselines import classical_register
from rocnet.config import PoseConfig
from rocnet.io import write_points
from rocnet.metrics import pair_errors
from rocnet.pretrained import load_pretrained, pretrained_path


def test_the_shipped_weights_register_held_back_pairs_as_the_card_claims():
    """Partial + noise pairs of generated shapes from seed 5 (training used seeds 100 and up):
    the card's partial + noise claims, median under 2 degrees and recall(5 deg) >= 0.75."""
    assert pretrained_path().stat().st_size < 20e6
    shapes, _ = load_generated(8, seed=5)
    rng = np.random.default_rng(0)
    rot, trans = [], []
    for shape in shapes:
        pair = make_pair(shape.points, "partial_noise", rng)
        result = register(pair.src, pair.tgt)  # no model: the shipped one
        r, t = pair_errors(result.transform[None], pair.transform[None])
        rot.append(r[0])
        trans.append(t[0])
    rot, trans = np.array(rot), np.array(trans)
    assert np.median(rot) < 2.0, rot
    assert np.mean((rot < 5) & (trans < 0.05)) >= 0.75, rot


def test_the_refit_on_candidates_makes_the_poses_of_rocnet_and_fpfh_more_accurate():
    """Held-back pairs (seed 5): the default pose (RANSAC, then the refit on each point's
    candidates) against the paper's RANSAC pose (``candidate_iters=0``), for the shipped model
    on low-overlap pairs of independent samples, what the point-to-plane refit is for (v19: a
    median 5.5 -> 2.0 degrees; on partial + noise its RANSAC pose is already within 0.35 and the
    refit barely moves it), and for FPFH + RANSAC, which gets the same refit on its nearest
    features, on partial + noise pairs (at low overlap its RANSAC pose is mostly wrong)."""
    shapes, _ = load_generated(6, seed=5)
    model = load_pretrained()
    methods = {
        "rocnet": (
            "low_overlap_independent",
            lambda pair, pose: register(pair.src, pair.tgt, model, pose=pose),
        ),
        "fpfh_ransac": (
            "partial_noise",
            lambda pair, pose: classical_register(pair.src, pair.tgt, "fpfh_ransac", pose=pose),
        ),
    }
    for name, (protocol, run) in methods.items():
        rng = np.random.default_rng(1)
        pairs = [make_pair(shape.points, protocol, rng) for shape in shapes]
        median = {}
        for pose in (PoseConfig(candidate_iters=0), PoseConfig()):
            rot = [
                pair_errors(run(pair, pose).transform[None], pair.transform[None])[0][0]
                for pair in pairs
            ]
            median[pose.candidate_iters] = float(np.median(rot))
        assert median[PoseConfig().candidate_iters] < 0.8 * median[0], (name, median)


def test_further_network_passes_lose_no_low_overlap_pair_and_refine_the_pose():
    """Held-back low-overlap pairs with independent samples (seed 5): the default network passes
    (each after the first on src moved by the pose so far) against the paper's one. A pass is
    kept only when its RANSAC has at least as many inliers, so no pair ends with fewer; no pair
    is lost within (5 deg, 0.05), and the median rotation error falls. On these 20 pairs, one
    pass -> three: v24 1.00 -> 1.00 within (5 deg, 0.05), median 1.43 -> 1.42 degrees, within 1
    degree 0.35 -> 0.45; v22 0.85 -> 0.85, 2.09 -> 1.55, 0.20 -> 0.45; v21 0.85 -> 0.85, 1.75 ->
    1.28, 0.30 -> 0.35; v20 0.90 -> 0.95, 1.75 -> 1.40; v15 with the default refit 0.85 -> 0.90,
    1.6 -> 1.4; with the Kabsch refit of sessions 14 to 19, v15 0.55 -> 0.70, 3.7 -> 3.7, v11
    0.50 -> 0.75, 4.8 -> 3.7."""
    shapes, _ = load_generated(20, seed=5)
    rng = np.random.default_rng(4)
    pairs = [make_pair(shape.points, "low_overlap_independent", rng) for shape in shapes]
    model = load_pretrained()
    default = PoseConfig().passes
    truth = np.stack([pair.transform for pair in pairs])
    recall, median, inliers = {}, {}, {}
    for n in (1, default):
        # the network's own poses: the FPFH fallback would mend some of either kind's misses
        results = [register(pair.src, pair.tgt, model, passes=n, fallback="none") for pair in pairs]
        rot, trans = pair_errors(np.stack([r.transform for r in results]), truth)
        recall[n], median[n] = np.mean((rot < 5) & (trans < 0.05)), np.median(rot)
        inliers[n] = np.array([r.inlier_count for r in results])
        kept = [r.network_pass for r in results]
    assert max(kept) > 1 and set(kept) <= set(range(1, default + 1)), kept
    assert (inliers[default] >= inliers[1]).all(), inliers
    assert recall[default] >= recall[1], recall
    assert median[default] < median[1], median


def test_register_without_a_model_in_a_fresh_process(tmp_path):
    pair = make_pair(
        load_generated(1, seed=6)[0][0].points, "partial_noise", np.random.default_rng(2)
    )  # a pair the shipped model gets right (with draw 1 it is 16 degrees off: exit 1)
    write_points(tmp_path / "a.ply", pair.src)
    write_points(tmp_path / "b.ply", pair.tgt)
    out = subprocess.run(
        [
            sys.executable,
            "-m",
            "pipelines.cli",
            "register",
            str(tmp_path / "a.ply"),
            str(tmp_path / "b.ply"),
            "--json",
        ],
        capture_output=True,
        text=True,
        timeout=300,
        cwd=tmp_path,
    )
    assert out.returncode == 0, out.stderr
    assert out.stderr.count("shipped pretrained weights") == 1
    assert '"transform"' in out.stdout


def test_import_pretrained_gives_a_version_that_evaluate_loads(tmp_path):
    import ray

    from datagen.sources import SourceConfig
    from pipelines.evaluate import EvalConfig, evaluate

    store, work = tmp_path / "store", tmp_path / "work"
    store.mkdir()
    work.mkdir()
    uri = f"sqlite:///{store / 'mlruns.db'}"
    env = {**os.environ, "MLFLOW_TRACKING_URI": uri}
    out = subprocess.run(
        [sys.executable, "-m", "pipelines.cli", "models", "import-pretrained"],
        capture_output=True,
        text=True,
        timeout=300,
        env=env,
        cwd=work,
    )
    assert out.returncode == 0, out.stderr
    assert "rocnet-pretrained v1 @pretrained" in out.stdout
    # The model's files go beside the store, not into the directory the command ran from.
    assert list(work.iterdir()) == []
    assert list((store / "mlartifacts").rglob("requirements.txt"))
    mlflow.set_tracking_uri(uri)
    cfg = EvalConfig(
        model="models:/rocnet-pretrained@pretrained",
        data="partial_noise",
        pairs=2,
        source=SourceConfig(count=2, seed=8),
        methods=("rocnet",),
        workers=1,
        out=str(tmp_path / "report"),
        tracking_uri=uri,
    )
    ray.init(num_cpus=1, include_dashboard=False, log_to_driver=False)
    try:
        result = evaluate(cfg, progress=False)
    finally:
        ray.shutdown()
    assert result["model"].version == 1
    assert result["table"]["partial_noise"]["rocnet"]["pairs"] == 2


def test_the_shipped_model_loads_once():
    assert load_pretrained() is load_pretrained()
    with pytest.raises(TypeError):
        load_pretrained("other")  # takes nothing: one model per process
