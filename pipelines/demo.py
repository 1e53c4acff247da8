"""The registration demo: train a small RoCNet on generated shapes for a fixed number of steps,
then register partial + noisy pairs of unseen shape instances: print the recovered transform of
the first next to the true one, and the median errors over all of them, without and with ICP.
Everything is generated; nothing is downloaded.

    python -m pipelines.demo [--config pipelines/configs/demo.yaml] [--workdir runs/demo] [k=v ...]
"""

from __future__ import annotations

import argparse
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from datagen.pairs import ProtocolParams, make_pair
from datagen.shapes import NUM_CATEGORIES, make_shape
from rocnet import ModelConfig, PoseConfig, RoCNet, register
from rocnet.config import config_to_dict, load_config
from rocnet.geometry import rotation_angle_deg
from rocnet.matching import dense_assignment, gap_loss
from rocnet.metrics import registration_metrics
from rocnet.model import save_checkpoint
from rocnet.registration import prepare

DEFAULT_CONFIG = Path(__file__).parent / "configs" / "demo.yaml"


@dataclass(frozen=True)
class DemoConfig:
    steps: int = 500
    lr: float = 1e-3
    train_points: int = 512
    test_points: int = 1024
    test_pairs: int = 8
    protocol: str = "partial_noise"
    seed: int = 0
    model: ModelConfig = field(default_factory=ModelConfig)
    pose: PoseConfig = field(default_factory=PoseConfig)


def protocol_params(points: int) -> ProtocolParams:
    """``points`` per cloud, cropped to 3/4 of them, as 768 of 1,024 in the paper."""
    return ProtocolParams(num_points=points, partial_points=points * 3 // 4)


def training_sample(pair, cfg: ModelConfig) -> dict[str, torch.Tensor]:
    """A Pair -> the network's inputs (prepared as ``register`` prepares them) and the dense
    ground truth, batch of one."""
    inputs = prepare(pair.src, pair.tgt, cfg).tensors()
    gt = dense_assignment(torch.as_tensor(pair.corr), len(pair.src), len(pair.tgt))[None]
    return {**inputs, "gt": gt}


def train(cfg: DemoConfig) -> RoCNet:
    torch.manual_seed(cfg.seed)
    rng = np.random.default_rng(cfg.seed)
    model = RoCNet(cfg.model).train()
    opt = torch.optim.Adam(model.parameters(), lr=cfg.lr)
    bar = tqdm(range(cfg.steps), desc="demo: training", unit="step", file=sys.stderr)
    for _ in bar:
        shape = make_shape(int(rng.integers(NUM_CATEGORIES)), seed=int(rng.integers(1, 2**31)))
        pair = make_pair(shape.points, cfg.protocol, rng, protocol_params(cfg.train_points))
        batch = training_sample(pair, cfg.model)
        out = model(batch["src"], batch["tgt"], batch["src_normals"], batch["tgt_normals"])
        loss = gap_loss(out["log_assignment"], batch["gt"], cfg.model.gap_alpha)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(model.parameters(), 1.0)
        opt.step()
        bar.set_postfix(loss=f"{loss.item():.3f}")
    return model.eval()


def main(args: argparse.Namespace) -> int:
    cfg = load_config(DemoConfig, args.config or DEFAULT_CONFIG, args.override)
    workdir = Path(args.workdir)
    workdir.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    model = train(cfg)
    ckpt = workdir / "demo.pt"
    save_checkpoint(ckpt, model, demo_config=config_to_dict(cfg))
    train_s = time.perf_counter() - t0

    # Test pairs: training draws shape seeds from [1, 2^31), so seed 0 instances are unseen.
    rng = np.random.default_rng(cfg.seed + 1)
    rows = {"RoCNet + RANSAC": [], "RoCNet + RANSAC + ICP": []}
    truths = []
    for i in range(cfg.test_pairs):
        shape = make_shape(int(rng.integers(NUM_CATEGORIES)), seed=0)
        pair = make_pair(shape.points, cfg.protocol, rng, protocol_params(cfg.test_points))
        truths.append(pair.transform)
        for name, icp in zip(rows, (False, True), strict=True):
            result = register(pair.src, pair.tgt, model, pose=cfg.pose, icp=icp)
            rows[name].append(result.transform)
            if i == 0 and not icp:
                first = (shape, pair, result)

    shape, pair, result = first
    rot_err = float(rotation_angle_deg(pair.transform[:3, :3].T @ result.transform[:3, :3]))
    t_err = float(np.linalg.norm(pair.transform[:3, 3] - result.transform[:3, 3]))
    np.set_printoptions(precision=4, suppress=True)
    print(f"\nTrained {cfg.steps} steps in {train_s:.0f} s; checkpoint: {ckpt}")
    print(
        f"Test pair: unseen instance of {shape.name}, protocol {cfg.protocol}, "
        f"{len(pair.src)} and {len(pair.tgt)} points"
    )
    print("True transform:\n", pair.transform)
    print("Recovered transform:\n", result.transform)
    print(
        f"Rotation error {rot_err:.3f} deg, translation error {t_err:.4f}; "
        f"{result.num_matches} matches, {result.inlier_count} RANSAC inliers, "
        f"{result.timings['total'] * 1000:.0f} ms"
    )
    print(f"\nOn {cfg.test_pairs} unseen {cfg.protocol} pairs:")
    print("| method | median rot. err (deg) | median trans. err | recall (5 deg, 0.05) |")
    print("|---|---|---|---|")
    for name, preds in rows.items():
        m = registration_metrics(np.stack(preds), np.stack(truths))
        print(
            f"| {name} | {m['rot_err_median']:.2f} | {m['trans_err_median']:.4f} "
            f"| {m['recall_5deg_0.05']:.2f} |"
        )
    print(f"\nRegister your own files: rocnet register a.ply b.ply --model {ckpt}")
    return 0


if __name__ == "__main__":
    from rocnet.cli import main as cli_main

    sys.exit(cli_main(["demo", *sys.argv[1:]]))
