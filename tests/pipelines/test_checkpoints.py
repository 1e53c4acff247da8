"""Fine-tuning from another model's checkpoint (``init_from``)."""

from __future__ import annotations

import pytest
import torch

from pipelines.checkpoints import init_weights
from rocnet.config import ModelConfig
from rocnet.model import RoCNet, save_checkpoint

TINY = ModelConfig(dim=16, heads=2, layers=1, dgcnn_k=4, dgcnn_channels=(8, 8), sinkhorn_iters=5)


def test_an_xyz_checkpoint_starts_a_ppf_model_with_all_but_its_first_layer(tmp_path, capsys):
    """The shipped xyz weights can start a rotation-invariant model: only the layer that sees
    the inputs is new."""
    from dataclasses import replace

    torch.manual_seed(0)
    save_checkpoint(tmp_path / "xyz.pt", RoCNet(TINY))
    theirs = torch.load(tmp_path / "xyz.pt", weights_only=True)["model"]
    torch.manual_seed(1)
    model = RoCNet(replace(TINY, dgcnn_input="ppf"))
    before = {k: v.clone() for k, v in model.state_dict().items()}
    init_weights(model, str(tmp_path / "xyz.pt"), torch.device("cpu"))
    for k, v in model.state_dict().items():
        if k.startswith("descriptor.convs.0."):
            assert torch.equal(v, before[k]), k  # its own fresh initialisation
        else:
            assert torch.equal(v, theirs[k]), k
    assert model.state_dict()["descriptor.convs.0.mlp.0.weight"].shape[1] == 4
    assert "starts afresh: descriptor.convs.0." in capsys.readouterr().err

    # Anything else that differs is still refused.
    wider = RoCNet(replace(TINY, dgcnn_input="ppf", dgcnn_channels=(8, 16)))
    with pytest.raises(ValueError, match="xyz.pt: its weights do not fit"):
        init_weights(wider, str(tmp_path / "xyz.pt"), torch.device("cpu"))


def test_a_checkpoint_starts_a_deeper_model_that_matches_as_it_did(tmp_path, capsys):
    """More attention layers than the checkpoint's: the deeper model's first scores are the
    checkpoint's, and training reaches the new layers; fewer layers are refused."""
    from dataclasses import replace

    torch.manual_seed(0)
    small = RoCNet(TINY).eval()
    save_checkpoint(tmp_path / "small.pt", small)
    deeper = RoCNet(replace(TINY, layers=3))
    init_weights(deeper, str(tmp_path / "small.pt"), torch.device("cpu"))
    assert "new identity layers: [1, 2]" in capsys.readouterr().err

    g = torch.Generator().manual_seed(2)
    src, tgt = torch.randn(1, 48, 3, generator=g), torch.randn(1, 40, 3, generator=g)
    ns = torch.nn.functional.normalize(torch.randn(1, 48, 3, generator=g), dim=-1)
    nt = torch.nn.functional.normalize(torch.randn(1, 40, 3, generator=g), dim=-1)
    with torch.no_grad():
        expected = small(src, tgt, ns, nt)["log_assignment"]
    out = deeper.eval()(src, tgt, ns, nt)["log_assignment"]
    torch.testing.assert_close(out, expected)

    out[0, :-1, :-1].diagonal().sum().neg().backward()
    grad = deeper.layers[2].cross_update.mlp[-1].weight.grad
    assert grad is not None and grad.abs().sum() > 0  # the new layer learns

    save_checkpoint(tmp_path / "deep.pt", deeper)
    with pytest.raises(ValueError, match="deep.pt: its weights do not fit"):
        init_weights(RoCNet(TINY), str(tmp_path / "deep.pt"), torch.device("cpu"))
