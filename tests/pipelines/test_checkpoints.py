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
