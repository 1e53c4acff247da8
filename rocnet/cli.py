"""The ``rocnet`` command line. Each subcommand is a thin layer over the library or a pipeline.

Exit status: 0 done (``register``: a pose was found); 1 it ran but gave no reliable result
(``register``: no pose, with the reason; a job that failed); 2 bad input, one line on standard
error naming the problem; 130 interrupted.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

from rocnet.io import JobError

EXIT_USAGE = 2


def _fmt_transform(t: np.ndarray) -> str:
    return "\n".join(" ".join(f"{v: .6f}" for v in row) for row in t)


def cmd_register(args: argparse.Namespace) -> int:
    from rocnet.config import PoseConfig, load_config
    from rocnet.geometry import apply_transform
    from rocnet.io import read_points, write_points
    from rocnet.registration import register

    device = [f"device={args.device}"] if args.device else []
    pose = load_config(PoseConfig, args.config, args.override + device)
    batch = args.pairs or args.folder
    if bool(batch) == bool(args.src or args.tgt) or (args.src is None) != (args.tgt is None):
        raise ValueError("give SRC and TGT, or one of --pairs CSV / --folder DIR with --out-dir")
    if batch:
        return _register_batch(args, pose)
    src, tgt = read_points(args.src), read_points(args.tgt)
    with tempfile.TemporaryDirectory(prefix="rocnet-model-") as cache:
        result = register(src, tgt, _model_path(args.model, cache), pose=pose,
                          names=(args.src, args.tgt))  # fmt: skip
    if args.out:
        moved = apply_transform(src, result.transform)  # with SRC's colours and normals
        write_points(args.out, moved, like=args.src, transform=result.transform)
    if args.viz:
        from rocnet.report import registration_figure

        registration_figure(src, tgt, result, Path(args.viz),
                            f"{Path(args.src).name} onto {Path(args.tgt).name}")  # fmt: skip
    if args.json:
        print(json.dumps(result.to_dict()))
    else:
        print(_fmt_transform(result.transform))
        status = "ok" if result.success else f"FAILED: {result.reason}"
        print(
            f"# {status}; {result.num_matches} matches, {result.inlier_count} inliers, "
            f"{result.timings['total'] * 1000:.0f} ms",
            file=sys.stderr,
        )
    return 0 if result.success else 1


def _model_path(model: str | None, cache: str) -> str | None:
    """--model as given: a registry version is resolved (MLFLOW_TRACKING_URI, else sqlite) and
    downloaded to ``cache``; a path or None (the shipped weights) is passed on."""
    if model and model.startswith("models:/"):
        from rocnet.registry import resolve

        _mlflow_env()
        ref = resolve(model, cache)
        print(f"# model {model} -> {ref.label}", file=sys.stderr)
        return ref.checkpoint
    return model


def _register_batch(args: argparse.Namespace, pose) -> int:
    """--pairs / --folder: one JSON line per pair on stdout and in OUT_DIR/results.jsonl, a
    progress bar and a summary on stderr. Exit 0 when every pair got a pose, else 1."""
    from rocnet.batch import done_pairs, pairs_from_csv, pairs_from_folder, run_batch
    from rocnet.model import RoCNet
    from rocnet.pretrained import load_pretrained

    if not args.out_dir:
        raise ValueError("--pairs and --folder need --out-dir")
    if args.pairs and args.folder:
        raise ValueError("give --pairs or --folder, not both")
    pairs = pairs_from_csv(args.pairs) if args.pairs else pairs_from_folder(args.folder)
    skipped = len(set(pairs) & done_pairs(Path(args.out_dir)))
    counts = {"registered": 0, "no pose": 0, "unreadable": 0}
    with tempfile.TemporaryDirectory(prefix="rocnet-model-") as cache:
        path = _model_path(args.model, cache)
        model = RoCNet.from_checkpoint(path) if path else load_pretrained()  # loaded once
        for row in run_batch(pairs, args.out_dir, model, pose, progress=sys.stderr.isatty()):
            print(json.dumps(row), flush=True)
            key = "unreadable" if "error" in row else "registered" if row["success"] else "no pose"
            counts[key] += 1
            if "error" in row:
                print(f"# skipped {row['src']} -> {row['tgt']}: {row['error']}", file=sys.stderr)
    print(f"# {len(pairs)} pairs: {counts['registered']} registered, {counts['no pose']} without "
          f"a reliable pose, {counts['unreadable']} unreadable, {skipped} already done "
          f"({Path(args.out_dir) / 'results.jsonl'})", file=sys.stderr)  # fmt: skip
    return 0 if counts["no pose"] == counts["unreadable"] == 0 else 1


def cmd_train(args: argparse.Namespace) -> int:
    import subprocess

    script = Path(__file__).resolve().parents[1] / "pipelines" / "train.py"
    if args.ray:  # Ray Train's TorchTrainer runs the same loop function on Ray workers
        cmd = [sys.executable, str(script), "--ray", str(args.nproc)]
        cmd += ["--gpu"] if args.gpu else []
    else:
        cmd = [sys.executable, "-m", "torch.distributed.run", "--standalone",
               f"--nproc-per-node={args.nproc}", f"--max-restarts={args.max_restarts}",
               str(script)]  # fmt: skip
    if args.config:
        cmd += ["--config", args.config]
    if args.resume or args.max_restarts:  # a restarted worker must continue, not start over
        cmd.append("--resume")
    return subprocess.call(cmd + args.override)


def cmd_models(args: argparse.Namespace) -> int:
    from rocnet.registry import list_versions, promote

    _mlflow_env()
    if args.models_command == "import-pretrained":
        from rocnet.registry import import_pretrained

        version = import_pretrained(args.name, args.alias)
        print(f"{args.name} v{version} @{args.alias}: the shipped pretrained weights "
              f"(models:/{args.name}@{args.alias})")  # fmt: skip
        return 0
    if args.models_command == "promote":
        promote(args.name, args.version, args.alias)
        print(f"{args.name}@{args.alias} -> version {args.version}")
        return 0
    rows = list_versions(args.name)
    for r in rows:
        aliases = ", ".join("@" + a for a in r["aliases"])
        print(f"{r['name']}  v{r['version']}  {aliases:20s}  run {r['run_id']}")
    if not rows:
        print("no registered models", file=sys.stderr)
    return 0


def _mlflow_env() -> None:
    import os

    os.environ.setdefault("MLFLOW_DISABLE_TELEMETRY", "true")
    os.environ.setdefault("MLFLOW_TRACKING_URI", "sqlite:///runs/mlruns.db")


def _version() -> str:
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version("rocnet")
    except PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def _settings_help() -> str:
    """Every key=value setting of ``register`` (PoseConfig) with its default."""
    import dataclasses

    from rocnet.config import PoseConfig

    rows = [f"  {f.name}={_show(f.default)}" for f in dataclasses.fields(PoseConfig)]
    return "settings (key=value, default shown):\n" + "\n".join(rows)


def _show(value) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, tuple):
        return "[" + ",".join(str(v) for v in value) + "]"
    return str(value)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="rocnet",
        description="RoCNet point cloud registration and its pipelines.",
        epilog="exit status: 0 done (register: a pose was found), 1 ran without a reliable "
        "result (register: no pose, and why) or a job failed, 2 bad input, 130 interrupted",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    p = sub.add_parser(
        "register",
        help="register SRC onto TGT and print the 4x4 transform",
        description="Register SRC onto TGT. Reads .ply .pcd .xyz .npy .txt .off (meshes are "
        "sampled on their surface). Prints the 4x4 transform mapping SRC into TGT's frame. "
        "Trailing key=value words override PoseConfig fields, e.g. icp=true top_k=128.",
        epilog=_settings_help(),
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("src", nargs="?")
    p.add_argument("tgt", nargs="?")
    p.add_argument("--pairs", help="a batch: CSV with 'src' and 'tgt' columns (needs --out-dir)")
    p.add_argument("--folder", help="a batch: each scan of this folder onto the one before it, "
                   "in name order (needs --out-dir)")  # fmt: skip
    p.add_argument("--out-dir", help="batch output: results.jsonl, one line per pair; a rerun "
                   "skips the pairs already there")  # fmt: skip
    p.add_argument(
        "--model",
        help="checkpoint path (.pt), models:/NAME@ALIAS or models:/NAME/N "
        "(default: the pretrained weights shipped with the package)",
    )
    p.add_argument("--out", help="write SRC, transformed into TGT's frame, to this file")
    p.add_argument("--viz", help="write a PNG: before, after, and the kept matches")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--config", help="YAML with pose-estimation settings (PoseConfig fields)")
    p.add_argument("--device", choices=("auto", "cpu", "cuda"), help="where the network runs "
                   "(the device= setting; auto: CUDA when present)")  # fmt: skip
    p.set_defaults(func=cmd_register)

    p = sub.add_parser(
        "datagen",
        help="generate shuffled, augmented training pairs into webdataset shards (Ray)",
        description="Source shapes -> pairs under the configured protocols -> webdataset "
        "shards, one Ray task per shard. Uses RAY_ADDRESS when set, else a local Ray. "
        "Trailing key=value words override the config, e.g. pairs_per_shape=8.",
    )
    p.add_argument("--config", default=None, help="YAML (default: pipelines/configs/datagen.yaml)")
    p.add_argument("--source", nargs=2, metavar=("KIND", "PATH"), help="override the source")
    p.add_argument("--out", help="output folder, or pipe:COMMAND with {name}")
    p.set_defaults(func=lambda a: __import__("pipelines.datagen").datagen.main(a))

    p = sub.add_parser(
        "train",
        help="DDP training on shards through torchrun, tracked and registered in MLflow",
        description="Launches pipelines/train.py with torchrun (--standalone). Trailing "
        "key=value words override TrainConfig fields, e.g. steps=1000 model.dim=64.",
    )
    p.add_argument("--config", default=None, help="YAML with TrainConfig fields")
    p.add_argument("--nproc", type=int, default=1, help="processes (torchrun) or Ray workers")
    p.add_argument(
        "--ray", action="store_true",
        help="run on Ray Train (TorchTrainer) instead of torchrun: RAY_ADDRESS, else a local Ray",
    )  # fmt: skip
    p.add_argument("--gpu", action="store_true", help="with --ray: one GPU per Ray worker")
    p.add_argument(
        "--max-restarts",
        type=int,
        default=0,
        help="torchrun: restart the workers "
        "this often after a failure (they resume from the last checkpoint)",
    )
    p.add_argument("--resume", action="store_true", help="continue from the last checkpoint")
    p.set_defaults(func=cmd_train)

    p = sub.add_parser(
        "evaluate",
        help="score a model against ICP / FPFH baselines on Ray workers; report + MLflow run",
        description="Evaluates --model (models:/NAME@ALIAS, models:/NAME/VERSION or a "
        "checkpoint) and the chosen methods on the same pairs, on Ray actors (RAY_ADDRESS, "
        "else a local Ray). Trailing key=value words override EvalConfig fields, e.g. pairs=64.",
    )
    p.add_argument("--config", default=None, help="YAML with EvalConfig fields")
    p.add_argument("--model", help="models:/NAME@ALIAS, models:/NAME/VERSION or a checkpoint")
    p.add_argument("--data", help="shard folder(s) or URL list, or protocols (comma-separated)")
    p.add_argument("--source", nargs="+", metavar="KIND [PATH]", help="source of generated pairs")
    p.add_argument(
        "--methods",
        nargs="+",
        help="rocnet rocnet_svd rocnet_icp icp fpfh_ransac "
        "fpfh_ransac_icp fpfh_fgr oracle (default: rocnet + the Open3D methods)",
    )
    p.add_argument("--out", help="report folder (default runs/evaluate)")
    p.add_argument(
        "--promote",
        action="store_true",
        help="move @champion to the model when it wins on promote_metric",
    )
    p.set_defaults(func=lambda a: __import__("pipelines.evaluate").evaluate.main(a))

    p = sub.add_parser("models", help="list registered models, move aliases (MLflow)")
    msub = p.add_subparsers(dest="models_command", required=True, metavar="ACTION")
    q = msub.add_parser("list", help="versions and aliases")
    q.add_argument("name", nargs="?")
    q = msub.add_parser("promote", help="point an alias at a version")
    q.add_argument("name")
    q.add_argument("version", type=int)
    q.add_argument("--alias", default="champion")
    q = msub.add_parser("import-pretrained", help="register the shipped weights as a version")
    q.add_argument("--name", default="rocnet-pretrained")
    q.add_argument("--alias", default="pretrained")
    p.set_defaults(func=cmd_models)

    p = sub.add_parser(
        "demo",
        help="the main job: Ray datagen -> DDP training -> MLflow registry -> Ray evaluator",
        description="The whole pipeline on the embedded generated shapes (no download), "
        "under --workdir; a rerun skips finished stages. Trailing key=value words override "
        "pipelines/configs/demo.yaml, e.g. train.steps=200 evaluate.workers=1.",
    )
    p.add_argument(
        "--config", default=None, help="demo YAML (default: pipelines/configs/demo.yaml)"
    )
    p.add_argument("--workdir", default="runs/demo", help="where every output goes")
    p.set_defaults(func=lambda a: __import__("pipelines.demo").demo.main(a))
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args, extra = parser.parse_known_args(argv)
    # Trailing key=value words override config fields (e.g. `icp=true model.dim=64`).
    args.override = [x for x in extra if "=" in x and not x.startswith("-")]
    unknown = [x for x in extra if x not in args.override]
    if unknown:
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    try:
        return args.func(args)
    except ValueError as e:
        message = " ".join(str(e).splitlines())
        print(f"rocnet {args.command}: error: {message}", file=sys.stderr)
        return EXIT_USAGE
    except JobError as e:
        print(f"rocnet {args.command}: failed: {' '.join(str(e).splitlines())}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 130


if __name__ == "__main__":
    sys.exit(main())
