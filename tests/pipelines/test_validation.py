"""The trainer's validation (``pipelines.validation.validate``), on real shards."""

from __future__ import annotations

from pathlib import Path

import torch

from datagen.pairs import ProtocolParams
from datagen.shards import plan, shard_samples, write_shard
from datagen.sources import load_generated
from pipelines.validation import validate
from rocnet import RoCNet
from rocnet.config import ModelConfig
from rocnet.pretrained import load_pretrained


def test_validation_reports_the_share_of_right_k_c_matches(tmp_path):
    """The shipped weights put most of their K_c matches on the true correspondences of easy
    partial + noise pairs; an untrained network of the same shape does not."""
    shapes, _ = load_generated(6, seed=31)
    params = ProtocolParams(num_points=512, partial_points=384)
    for i, items in enumerate(plan(6, 1, {"partial_noise": 1.0}, 3, 0)):
        samples, _ = shard_samples(shapes, items, i, 0, params, ModelConfig())
        write_shard(str(tmp_path), f"shard-{i:06d}.tar", samples)
    urls = sorted(str(p) for p in Path(tmp_path).glob("shard-*.tar"))
    cpu = torch.device("cpu")

    shipped = validate(load_pretrained(), urls, 6, "fp32", cpu)
    torch.manual_seed(0)
    untrained = validate(RoCNet(load_pretrained().config), urls, 6, "fp32", cpu)
    assert shipped["val_kc_inlier_ratio"] > 0.5, shipped
    assert untrained["val_kc_inlier_ratio"] < 0.2, untrained
    assert shipped["val_recall_5deg_0.05"] > untrained["val_recall_5deg_0.05"]
