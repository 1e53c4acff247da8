"""The ``rocnet`` command: it only assembles the jobs. Each job module owns its flags
(``add_arguments``) and its ``main(args) -> exit status``.

Lazy loading is the point here, and only here: a job's module is imported when its command runs,
so ``rocnet register`` works on the light install (``pip install rocnet``) and a pipeline command
without ``rocnet[pipeline]`` fails with one line naming the extra.

Exit status: 0 done (``register``: a pose was found); 1 it ran but gave no reliable result
(``register``: no pose, with the reason), a job failed, or the job's extra is not installed;
2 bad input, one line on standard error naming the problem; 130 interrupted.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from importlib.metadata import PackageNotFoundError, version

from rocnet.io import JobError

EXIT_FAILED, EXIT_USAGE, EXIT_INTERRUPTED = 1, 2, 130

# name -> (module, one line for `rocnet --help`)
COMMANDS = {
    "register": ("pipelines.register", "register SRC onto TGT and print the 4x4 transform"),
    "datagen": (
        "pipelines.datagen",
        "generate shuffled, augmented training pairs into webdataset shards (Ray)",
    ),
    "train": (
        "pipelines.train",
        "DDP training on shards through torchrun, tracked and registered in MLflow",
    ),
    "evaluate": (
        "pipelines.evaluate",
        "score a model against ICP / FPFH baselines on Ray workers; report + MLflow run",
    ),
    "models": ("pipelines.models", "list registered models, move aliases (MLflow)"),
    "demo": (
        "pipelines.demo",
        "the main job: Ray datagen -> DDP training -> MLflow registry -> Ray evaluator",
    ),
}
# What `pip install 'rocnet[pipeline]'` adds (pyproject.toml); a job missing one of them says so.
PIPELINE_EXTRA = ("ray", "webdataset", "mlflow", "h5py", "matplotlib")


class MissingExtra(Exception):
    pass


def missing_extra(module: str | None) -> str:
    top = (module or "").split(".")[0]
    return f"needs the pipeline extra (no module {top!r}): pip install 'rocnet[pipeline]'"


def load_job(command: str):
    """The job module of ``command``; a missing pipeline dependency -> MissingExtra."""
    try:
        return importlib.import_module(COMMANDS[command][0])
    except ModuleNotFoundError as e:
        if (e.name or "").split(".")[0] in PIPELINE_EXTRA:
            raise MissingExtra(missing_extra(e.name)) from None
        raise


def _version() -> str:
    try:
        return version("rocnet")
    except PackageNotFoundError:  # run from a checkout that was never installed
        return "unknown (not installed)"


def build_parser(command: str | None) -> argparse.ArgumentParser:
    """Every command is listed; only ``command``'s job is imported and given its flags."""
    parser = argparse.ArgumentParser(
        prog="rocnet",
        description="RoCNet point cloud registration and its pipelines.",
        epilog="exit status: 0 done (register: a pose was found), 1 ran without a reliable "
        "result (register: no pose, and why), a job failed or its extra is missing, 2 bad "
        "input, 130 interrupted",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {_version()}")
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, (_, help_) in COMMANDS.items():
        p = sub.add_parser(name, help=help_, description=help_)
        if name == command:
            job = load_job(name)
            job.add_arguments(p)
            p.set_defaults(func=job.main)
    return parser


def parse_args(argv: list[str]) -> argparse.Namespace:
    """The command line -> its job's arguments, with ``override``: the trailing key=value words
    that override config fields (e.g. ``icp=true model.dim=64``). Raises MissingExtra."""
    command = next((a for a in argv if not a.startswith("-")), None)
    parser = build_parser(command if command in COMMANDS else None)
    args, extra = parser.parse_known_args(argv)
    args.override = [x for x in extra if "=" in x and not x.startswith("-")]
    unknown = [x for x in extra if x not in args.override]
    if unknown:
        parser.error(f"unrecognized arguments: {' '.join(unknown)}")
    return args


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        args = parse_args(argv)
        return args.func(args)
    except MissingExtra as e:
        print(f"rocnet {argv[0] if argv else ''}: {e}", file=sys.stderr)
        return EXIT_FAILED
    except ModuleNotFoundError as e:  # a job reached a pipeline module it imports late
        if (e.name or "").split(".")[0] not in PIPELINE_EXTRA:
            raise
        print(f"rocnet {args.command}: {missing_extra(e.name)}", file=sys.stderr)
        return EXIT_FAILED
    except ValueError as e:
        print(f"rocnet {args.command}: error: {' '.join(str(e).splitlines())}", file=sys.stderr)
        return EXIT_USAGE
    except JobError as e:
        print(f"rocnet {args.command}: failed: {' '.join(str(e).splitlines())}", file=sys.stderr)
        return EXIT_FAILED
    except KeyboardInterrupt:
        return EXIT_INTERRUPTED


if __name__ == "__main__":
    sys.exit(main())
