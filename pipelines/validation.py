"""Validation during training, on the first pairs of fixed validation shards."""

from __future__ import annotations

import itertools

import numpy as np
import torch

from rocnet import precision
from rocnet.config import PoseConfig
from rocnet.data import reader
from rocnet.evaluation import INLIER_RATIO
from rocnet.matching import gap_loss, mutual_max
from rocnet.metrics import match_inliers, matching_metrics, registration_metrics
from rocnet.model import RoCNet
from rocnet.registration import pose_from_assignment


def inputs(batch: dict, device: torch.device) -> dict[str, torch.Tensor]:
    return {k: batch[k].to(device) for k in ("src", "tgt", "src_normals", "tgt_normals")}


@torch.no_grad()
def validate(model: RoCNet, urls: list[str], pairs: int, mode: str, device) -> dict[str, float]:
    """On the first ``pairs`` pairs of ``urls``: the gap loss, Table 5's matching metrics, and
    the registration metrics of ``register``'s pose estimation (``pose_from_assignment``), and
    the median share of the K_c matches that are right (``kc_inlier_ratio``, as the evaluator's).
    ``mode`` is the precision policy (rocnet.precision)."""
    pose = PoseConfig()
    model.eval()
    preds, truths, losses, estimates, poses, kc = [], [], [], [], [], []
    for batch in itertools.islice(reader(urls, batch_size=1, normalize=True), pairs):
        with precision.autocast(mode, device):
            out = model(**inputs(batch, device))
        losses.append(gap_loss(out["log_assignment"], batch["gt"].to(device)).item())
        match = mutual_max(out["log_assignment"])[0][0].cpu().numpy()
        gt = batch["gt"][0, :-1].argmax(-1).numpy()
        gt[gt == batch["gt"].shape[-1] - 1] = -1
        preds.append(match)
        truths.append(gt)
        src, tgt = batch["src"][0].numpy(), batch["tgt"][0].numpy()
        rows, cols, _, est = pose_from_assignment(out["log_assignment"], src, tgt, pose)
        estimates.append(est.transform)  # a failure's identity is counted
        poses.append(batch["pose"][0].numpy())
        right = match_inliers(src, tgt, poses[-1], np.stack([rows, cols], 1), INLIER_RATIO)
        kc.append(float(right.mean()) if len(right) else 0.0)
    model.train()
    if not preds:
        return {}
    m = matching_metrics(np.concatenate(preds), np.concatenate(truths))
    r = registration_metrics(np.stack(estimates), np.stack(poses))
    return (
        {f"val_{k}": v for k, v in m.items()}
        | {f"val_{k}": v for k, v in r.items()}
        | {"val_loss": float(np.mean(losses)), "val_kc_inlier_ratio": float(np.median(kc))}
    )
