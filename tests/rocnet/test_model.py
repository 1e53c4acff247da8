import pickle

import numpy as np
import pytest
import torch

from rocnet import ModelConfig, RoCNet
from rocnet.model import save_checkpoint
from tests.helpers import TINY, tensors


def random_clouds(g: torch.Generator, n: int, m: int):
    """Two random clouds (1, n, 3), (1, m, 3) and random unit normals for them."""
    src, tgt = torch.randn(1, n, 3, generator=g), torch.randn(1, m, 3, generator=g)
    ns = torch.nn.functional.normalize(torch.randn(1, n, 3, generator=g), dim=-1)
    nt = torch.nn.functional.normalize(torch.randn(1, m, 3, generator=g), dim=-1)
    return src, tgt, ns, nt


def test_a_tiny_model_overfits_one_pair(overfit):
    """The loss falls tenfold and the mutual-max matches reach 90% precision (80 steps)."""
    first, last = np.mean(overfit.losses[:3]), np.mean(overfit.losses[-3:])
    assert last < first / 10, (first, last)
    assert overfit.precision >= 0.9


def test_assignment_is_permutation_equivariant():
    torch.manual_seed(0)
    model = RoCNet(TINY).eval()
    g = torch.Generator().manual_seed(1)
    src, tgt, ns, nt = random_clouds(g, 60, 50)
    perm = torch.randperm(60, generator=g)
    with torch.no_grad():
        a = model(src, tgt, ns, nt)["log_assignment"]
        b = model(src[:, perm], tgt, ns[:, perm], nt)["log_assignment"]
    torch.testing.assert_close(b[:, :-1], a[:, :-1][:, perm], atol=1e-4, rtol=1e-4)


@pytest.mark.parametrize("normal_angle", ["signed", "unsigned"])
def test_only_an_unsigned_model_ignores_which_sign_the_normals_got(normal_angle):
    """Eq. (1) can give one surface point opposite normal signs in two views; with
    ``normal_angle: unsigned`` the matches are the same whatever the signs."""
    from dataclasses import replace

    torch.manual_seed(0)
    model = RoCNet(replace(TINY, normal_angle=normal_angle, attention_mode="exact")).eval()
    g = torch.Generator().manual_seed(3)
    src, tgt, ns, nt = random_clouds(g, 48, 40)
    flip = torch.where(torch.rand(1, 48, 1, generator=g) < 0.3, -1.0, 1.0)
    with torch.no_grad():
        a = model(src, tgt, ns, nt)["log_assignment"]
        b = model(src, tgt, ns * flip, nt)["log_assignment"]
    if normal_angle == "unsigned":
        torch.testing.assert_close(b, a, atol=1e-6, rtol=0)
    else:  # an untrained model's geometric term is small, but a hundred times that tolerance
        assert (b - a).abs().max() > 1e-4


def test_batched_equals_unbatched():
    torch.manual_seed(0)
    model = RoCNet(TINY).eval()
    g = torch.Generator().manual_seed(2)
    x = [torch.randn(2, 40, 3, generator=g) for _ in range(2)]
    n = [
        torch.nn.functional.normalize(torch.randn(2, 40, 3, generator=g), dim=-1) for _ in range(2)
    ]
    with torch.no_grad():
        both = model(x[0], x[1], n[0], n[1])["log_assignment"]
        one = model(x[0][1:], x[1][1:], n[0][1:], n[1][1:])["log_assignment"]
    torch.testing.assert_close(both[1:], one, atol=1e-4, rtol=1e-4)


def test_checkpoint_round_trip_with_weights_only(overfit, tmp_path):
    path = tmp_path / "model.pt"
    save_checkpoint(path, overfit.model, step=80)
    assert not list(tmp_path.glob("*.tmp"))
    payload = torch.load(path, weights_only=True)  # plain containers and tensors only
    assert payload["model_config"]["dim"] == TINY.dim and payload["step"] == 80
    loaded = RoCNet.from_checkpoint(path)
    assert loaded.config == overfit.model.config
    x = tensors(overfit.pair)
    with torch.no_grad():
        torch.testing.assert_close(loaded(**x)["scores"], overfit.model(**x)["scores"])


def test_a_pickled_payload_is_refused(tmp_path):
    class Evil:
        def __reduce__(self):
            return (print, ("owned",))

    path = tmp_path / "evil.pt"
    path.write_bytes(pickle.dumps({"model": Evil(), "model_config": {}}, protocol=2))
    with pytest.raises(ValueError, match="cannot be loaded safely"):
        RoCNet.from_checkpoint(path)


def test_bad_checkpoints_are_clear_errors(tmp_path):
    with pytest.raises(ValueError, match="not found"):
        RoCNet.from_checkpoint(tmp_path / "missing.pt")
    (tmp_path / "junk.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="junk.pt"):
        RoCNet.from_checkpoint(tmp_path / "junk.pt")
    torch.save({"model": RoCNet(TINY).state_dict(), "model_config": {"dim": 64}}, tmp_path / "x.pt")
    with pytest.raises(ValueError, match="do not fit"):
        RoCNet.from_checkpoint(tmp_path / "x.pt")


def test_paper_defaults():
    c = ModelConfig()
    assert (c.dim, c.heads, c.layers, c.dgcnn_k) == (96, 4, 6, 20)
    assert (c.normal_radius, c.normal_max_nn, c.gap_alpha) == (0.3, 128, 0.5)


@pytest.mark.parametrize("dgcnn_input", ["xyz", "ppf"])
def test_only_a_ppf_model_matches_a_rotated_cloud_as_it_matched_the_original(dgcnn_input):
    """``dgcnn_input: ppf`` makes the whole network rotation-invariant: a scan at any pose gets
    the same matches. The paper's xyz input must learn the rotations, and sees this one anew."""
    from dataclasses import replace

    from scipy.spatial.transform import Rotation

    torch.manual_seed(0)
    model = RoCNet(replace(TINY, dgcnn_input=dgcnn_input, normal_angle="unsigned")).eval()
    g = torch.Generator().manual_seed(4)
    src, tgt, ns, nt = random_clouds(g, 48, 40)
    rot = torch.tensor(Rotation.from_euler("xyz", [170, -60, 95], degrees=True).as_matrix())
    rot = rot.float()
    flip = torch.where(torch.rand(1, 48, 1, generator=g) < 0.3, -1.0, 1.0)
    with torch.no_grad():
        a = model(src, tgt, ns, nt)["log_assignment"]
        b = model(src @ rot.T + 0.7, tgt, ns @ rot.T * flip, nt)["log_assignment"]
    if dgcnn_input == "ppf":
        torch.testing.assert_close(b, a, atol=1e-4, rtol=0)
    else:
        assert (b - a).abs().max() > 1e-2


def test_a_ppf_descriptor_without_normals_is_a_clear_error():
    from rocnet.descriptor import DGCNN

    with pytest.raises(ValueError, match="needs the points' normals"):
        DGCNN(16, (8, 8), k=4, inputs="ppf")(torch.randn(1, 10, 3))


def test_the_fpfh_input_describes_a_surface_as_it_lies_not_as_it_is_posed():
    """``local_features: fpfh`` feeds each point's FPFH (rocnet.fpfh.point_fpfh): three
    histograms, each of unit norm after the Hellinger map, that a rigid motion leaves nearly as
    they were (the normals move with the cloud exactly, but rounding moves a pair's angles
    across a bin edge now and then, and the square root magnifies it in nearly empty bins),
    and that tell different parts of a surface apart."""
    from datagen.shapes import make_shape
    from rocnet.fpfh import point_fpfh
    from rocnet.geometry import apply_transform, random_pose
    from rocnet.normals import estimate_normals

    points = make_shape(3, 0).points[:1024]
    points = (points - points.mean(0)) / np.linalg.norm(points - points.mean(0), axis=1).max()
    normals = estimate_normals(points, 0.3, 128)
    feats = point_fpfh(points, normals)
    assert feats.shape == (1024, 33) and feats.dtype == np.float32
    np.testing.assert_allclose((feats**2).reshape(-1, 3, 11).sum(-1), 1.0, atol=1e-5)

    pose = random_pose(np.random.default_rng(0), 180.0, 0.5)
    moved = point_fpfh(apply_transform(points, pose), normals @ pose[:3, :3].T)
    same = np.abs(moved - feats).max(1) < 0.05
    assert same.mean() > 0.97, same.mean()
    # Not a constant: two points' features differ by more than a rigid motion changes one's.
    spread = np.linalg.norm(feats[:, None] - feats[None, ::64], axis=-1)
    assert np.median(spread) > 20 * np.median(np.linalg.norm(moved - feats, axis=1))


def test_an_fpfh_model_starts_as_its_xyz_checkpoint_and_trains_its_fpfh_input(tmp_path, capsys):
    """Fine-tuned from an xyz checkpoint (``init_from``), the model with the FPFH input
    returns the checkpoint's assignment until it trains, training reaches the FPFH MLP, and
    the trained model's checkpoint loads with its config."""
    from dataclasses import replace

    from pipelines.checkpoints import init_weights
    from rocnet.matching import dense_assignment, gap_loss

    torch.manual_seed(0)
    xyz = RoCNet(TINY).eval()
    save_checkpoint(tmp_path / "xyz.pt", xyz)
    model = RoCNet(replace(TINY, local_features="fpfh"))
    init_weights(model, str(tmp_path / "xyz.pt"), torch.device("cpu"))
    assert "starts afresh: local.*" in capsys.readouterr().err
    g = torch.Generator().manual_seed(3)
    src, tgt, ns, nt = random_clouds(g, 64, 64)
    src, tgt = src / 3, tgt / 3  # inside the unit sphere, where fpfh_radii are meant
    with torch.no_grad():
        before = xyz(src, tgt, ns, nt)["log_assignment"]
    torch.testing.assert_close(model.eval()(src, tgt, ns, nt)["log_assignment"], before)

    gt = dense_assignment(torch.stack([torch.arange(64), torch.arange(64)], 1), 64, 64)[None]
    model.train()
    opt = torch.optim.Adam(model.parameters(), lr=1e-2)
    for _ in range(3):
        loss = gap_loss(model(src, tgt, ns, nt)["log_assignment"], gt, TINY.gap_alpha)
        opt.zero_grad()
        loss.backward()
        opt.step()
    assert model.local.mlp[-1].weight.abs().sum() > 0  # the FPFH input now counts
    model.eval()
    save_checkpoint(tmp_path / "fpfh.pt", model)
    loaded = RoCNet.from_checkpoint(tmp_path / "fpfh.pt")
    assert loaded.config.local_features == "fpfh"
    with torch.no_grad():
        after = model(src, tgt, ns, nt)["log_assignment"]
        torch.testing.assert_close(loaded(src, tgt, ns, nt)["log_assignment"], after)
    assert not torch.allclose(after, before)
