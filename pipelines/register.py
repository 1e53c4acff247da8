"""``rocnet register``: one pair, or a batch of pairs, with the library's ``register()``.

    rocnet register SRC TGT [--model M] [--out F] [--viz F.png] [--json] [key=value ...]
    rocnet register --pairs pairs.csv --out-dir DIR      # or --folder SCANS --out-dir DIR

Runs on the light install; ``--model models:/...`` needs MLflow, and ``--viz`` matplotlib.
"""

from __future__ import annotations

import argparse
import dataclasses
import importlib.util
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from rocnet.batch import done_pairs, pairs_from_csv, pairs_from_folder, run_batch
from rocnet.config import PoseConfig, load_config
from rocnet.geometry import apply_transform
from rocnet.io import read_points, write_points
from rocnet.model import RoCNet
from rocnet.pretrained import load_pretrained
from rocnet.registration import register
from rocnet.registry import default_tracking, resolve
from rocnet.report import registration_figure  # imports matplotlib only when it draws


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Register SRC onto TGT. Reads .ply .pcd .xyz .npy .txt .off (meshes are sampled on "
        "their surface). Prints the 4x4 transform mapping SRC into TGT's frame. Trailing "
        "key=value words override PoseConfig fields, e.g. icp=true top_k=128."
    )
    p.epilog = settings_help()
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.add_argument("src", nargs="?")
    p.add_argument("tgt", nargs="?")
    p.add_argument("--pairs", help="a batch: CSV with 'src' and 'tgt' columns (needs --out-dir)")
    p.add_argument(
        "--folder",
        help="a batch: each scan of this folder onto the one before it, in name order "
        "(needs --out-dir)",
    )
    p.add_argument(
        "--out-dir",
        help="batch output: results.jsonl, one line per pair; a rerun skips the pairs done",
    )
    p.add_argument(
        "--model",
        help="checkpoint path (.pt), models:/NAME@ALIAS or models:/NAME/N "
        "(default: the pretrained weights shipped with the package)",
    )
    p.add_argument("--out", help="write SRC, transformed into TGT's frame, to this file")
    p.add_argument("--viz", help="write a PNG: before, after, and the kept matches")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--config", help="YAML with pose-estimation settings (PoseConfig fields)")
    p.add_argument(
        "--device",
        choices=("auto", "cpu", "cuda"),
        help="where the network runs (the device= setting; auto: CUDA when present)",
    )


def settings_help() -> str:
    """Every key=value setting (PoseConfig) with its default."""
    rows = [f"  {f.name}={_show(f.default)}" for f in dataclasses.fields(PoseConfig)]
    return "settings (key=value, default shown):\n" + "\n".join(rows)


def _show(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, tuple):
        return "[" + ",".join(str(v) for v in value) + "]"
    return str(value)


def main(args: argparse.Namespace) -> int:
    device = [f"device={args.device}"] if args.device else []
    pose = load_config(PoseConfig, args.config, args.override + device)
    batch = args.pairs or args.folder
    if bool(batch) == bool(args.src or args.tgt) or (args.src is None) != (args.tgt is None):
        raise ValueError("give SRC and TGT, or one of --pairs CSV / --folder DIR with --out-dir")
    if args.viz and importlib.util.find_spec("matplotlib") is None:
        raise ValueError("--viz needs matplotlib: pip install 'rocnet[pipeline]'")
    if batch:
        return register_batch(args, pose)
    src, tgt = read_points(args.src), read_points(args.tgt)
    with tempfile.TemporaryDirectory(prefix="rocnet-model-") as cache:
        path = model_path(args.model, cache)
        result = register(src, tgt, path, pose=pose, names=(args.src, args.tgt))
    if args.out:
        moved = apply_transform(src, result.transform)  # with SRC's colours and normals
        write_points(args.out, moved, like=args.src, transform=result.transform)
    if args.viz:
        title = f"{Path(args.src).name} onto {Path(args.tgt).name}"
        registration_figure(src, tgt, result, Path(args.viz), title)
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(format_transform(result.transform))
        status = "ok" if result.success else f"FAILED: {result.reason}"
        if result.pose_source != "rocnet":  # PoseConfig.fallback
            status += f" (the pose is the {result.pose_source} fallback's)"
        print(
            f"# {status}; {result.num_matches} matches, {result.inlier_count} inliers, "
            f"{result.timings['total'] * 1000:.0f} ms",
            file=sys.stderr,
        )
    return 0 if result.success else 1


def format_transform(t: np.ndarray) -> str:
    return "\n".join(" ".join(f"{v: .6f}" for v in row) for row in t)


def model_path(model: str | None, cache: str) -> str | None:
    """--model as given: a registry version is resolved (MLFLOW_TRACKING_URI, else the local
    sqlite store) and downloaded to ``cache``; a path or None (the shipped weights) passes."""
    if model and model.startswith("models:/"):
        if importlib.util.find_spec("mlflow") is None:
            raise ValueError(f"--model {model}: needs MLflow: pip install 'rocnet[pipeline]'")
        default_tracking()
        ref = resolve(model, cache)
        print(f"# model {model} -> {ref.label}", file=sys.stderr)
        return ref.checkpoint
    return model


def register_batch(args: argparse.Namespace, pose: PoseConfig) -> int:
    """--pairs / --folder: one JSON line per pair on stdout and in OUT_DIR/results.jsonl, a
    progress bar and a summary on stderr. Exit 0 when every pair got a pose, else 1."""
    if not args.out_dir:
        raise ValueError("--pairs and --folder need --out-dir")
    if args.pairs and args.folder:
        raise ValueError("give --pairs or --folder, not both")
    pairs = pairs_from_csv(args.pairs) if args.pairs else pairs_from_folder(args.folder)
    skipped = len(set(pairs) & done_pairs(Path(args.out_dir)))
    counts = {"registered": 0, "no pose": 0, "unreadable": 0}
    with tempfile.TemporaryDirectory(prefix="rocnet-model-") as cache:
        path = model_path(args.model, cache)
        model = RoCNet.from_checkpoint(path) if path else load_pretrained()  # loaded once
        for row in run_batch(pairs, args.out_dir, model, pose, progress=sys.stderr.isatty()):
            print(json.dumps(row), flush=True)
            key = "unreadable" if "error" in row else "registered" if row["success"] else "no pose"
            counts[key] += 1
            if "error" in row:
                print(f"# skipped {row['src']} -> {row['tgt']}: {row['error']}", file=sys.stderr)
    print(
        f"# {len(pairs)} pairs: {counts['registered']} registered, {counts['no pose']} without "
        f"a reliable pose, {counts['unreadable']} unreadable, {skipped} already done "
        f"({Path(args.out_dir) / 'results.jsonl'})",
        file=sys.stderr,
    )
    return 0 if counts["no pose"] == counts["unreadable"] == 0 else 1
