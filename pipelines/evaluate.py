"""``rocnet evaluate``: a registered model (or a checkpoint) against the classical methods, on the
same test pairs in the same run, spread over Ray actors; metrics, a report, an MLflow run.

    rocnet evaluate --model models:/rocnet@candidate --data runs/demo/shards/test
    rocnet evaluate --model models:/rocnet/3 --data partial_noise,low_overlap \\
        --source modelnet_resampled /data/modelnet40_normal_resampled --methods rocnet icp
    rocnet evaluate --model ckpt.pt --data real --source scans ../shared/data/bunny

``--data`` is a shard folder (or several, comma-separated, or a list file of URLs), or protocol
names for pairs generated on the fly from ``--source`` (``eval_pairs``). The pairs are scored on
Ray actors (``actor_pool``), the model may take ``@champion`` (``promotion``), and the run is
logged to MLflow (``tracking``). ``RAY_ADDRESS`` and ``MLFLOW_TRACKING_URI`` point it at a
cluster and a tracking server.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from dataclasses import dataclass, field
from pathlib import Path

import mlflow

from datagen.pairs import ProtocolParams
from datagen.sources import SourceConfig
from pipelines.actor_pool import run_pairs
from pipelines.eval_pairs import test_pairs
from pipelines.promotion import decide_promotion
from pipelines.ray_cluster import ray_session
from pipelines.tracking import flatten, tracking_uri, use_experiment
from rocnet.baselines import BaselineParams
from rocnet.config import PoseConfig, config_to_dict, load_config
from rocnet.evaluation import DEFAULT_METHODS, MODEL_METHODS, aggregate, check_methods
from rocnet.io import atomic_write
from rocnet.registry import DEFAULT_TRACKING_URI, ModelRef, promote, resolve, resolve_version
from rocnet.report import markdown_table, write_report


@dataclass(frozen=True)
class EvalConfig:
    model: str | None = None  # models:/NAME@ALIAS, models:/NAME/VERSION, or a checkpoint path
    data: str = "partial_noise"  # shard folder(s) / URL list, or protocol names (comma-separated)
    source: SourceConfig = field(default_factory=lambda: SourceConfig(count=64, seed=7))
    pairs: int = 32  # per protocol, for generated pairs
    max_pairs: int | None = None  # a cap on pairs read from shards
    methods: tuple[str, ...] = DEFAULT_METHODS
    params: ProtocolParams = field(default_factory=ProtocolParams)
    pose: PoseConfig = field(default_factory=PoseConfig)
    baseline: BaselineParams = field(default_factory=BaselineParams)
    workers: int = 2
    seed: int = 0
    # Each test pair seen in a frame turned by up to this many degrees about a random axis, both
    # clouds alike (pipelines.eval_pairs.turned_frames): src out of its shape's own frame, as a
    # user's scan is. 0: the pairs as made.
    frame_deg: float = 0.0
    figures: int = 3  # pairs drawn in the report
    out: str = "runs/evaluate"
    cache: str | None = None  # registry downloads (default: OUT/.models)
    tracking_uri: str = DEFAULT_TRACKING_URI  # MLFLOW_TRACKING_URI wins when set
    experiment: str = "rocnet-eval"
    track: bool = True
    promote: bool = False  # move @champion to the model when it wins (see decide_promotion)
    promote_metric: str = "recall_5deg_0.05"
    promote_alias: str = "champion"


def models_to_score(cfg: EvalConfig, cache: str) -> tuple[dict, ModelRef | None, int | None]:
    """The model, pinned to its version, and the current champion beside it when it is another
    version -> (refs for the actors, the model, the champion's version or None)."""
    if not cfg.model:
        return {}, None, None
    ref = resolve(cfg.model, cache)  # a clear error for an unknown name/alias/version
    pinned = f"models:/{ref.name}/{ref.version}" if ref.name else cfg.model
    refs = {"rocnet": {"uri": pinned, "cache": cache}}
    print(f"evaluate: model {cfg.model} -> {ref.label}", file=sys.stderr)
    champion = None
    if ref.name and (cfg.promote or "champion" in cfg.methods):
        try:
            name, version = resolve_version(f"models:/{ref.name}@{cfg.promote_alias}")
        except ValueError:
            version = None  # no champion yet
        if version is not None and version != ref.version:
            champion = version
            refs["champion"] = {"uri": f"models:/{name}/{version}", "cache": cache}
    return refs, ref, champion


def evaluate(cfg: EvalConfig, progress: bool = True) -> dict:
    """The whole evaluation. Returns {"table", "rows", "run_id", "model", "promoted", ...}."""
    methods = check_methods(cfg.methods)
    if cfg.promote and cfg.pose.fallback != "none":  # promotion compares the models' own poses
        print(
            "evaluate: promote scores the network's pose alone (pose.fallback=none)",
            file=sys.stderr,
        )
        cfg = dataclasses.replace(cfg, pose=dataclasses.replace(cfg.pose, fallback="none"))
    uses_model = [m for m in methods if m in MODEL_METHODS]
    if uses_model and not cfg.model:
        raise ValueError(f"--model: needed by methods {uses_model}")
    uri = tracking_uri(cfg.tracking_uri)
    if cfg.track or str(cfg.model or "").startswith("models:/"):
        mlflow.set_tracking_uri(uri)
    cache = str(Path(cfg.cache or Path(cfg.out) / ".models").resolve())
    refs, model_ref, champion = models_to_score(cfg, cache)
    if champion is not None and "champion" not in methods:
        methods = (*methods, "champion")
    if "champion" in methods and "champion" not in refs:
        methods = tuple(m for m in methods if m != "champion")
    cfg_run = dataclasses.replace(cfg, methods=methods)

    pairs, manifest, total = test_pairs(cfg_run)
    with ray_session(max(cfg.workers, 1)):
        rows, figures = run_pairs(pairs, refs, cfg_run, uri, progress, total)
    if not rows:
        raise ValueError(f"--data {cfg.data}: no test pairs")
    table = aggregate(rows)
    promoted, why = False, ""
    if cfg.promote and model_ref is not None and model_ref.name:
        promoted, why = decide_promotion(table, cfg.promote_metric, champion is not None)
    data_hash = (manifest or {}).get("config_hash", "")
    header = report_header(cfg_run, model_ref, champion, rows, manifest, promoted, why)
    out = Path(cfg.out)
    paths = write_report(out, rows, table, header, figures)
    with atomic_write(out / "table.json") as f:
        f.write(json.dumps(table, indent=1).encode())
    paths.append(out / "table.json")
    run_id = None
    if cfg.track:
        run_id = log_run(cfg_run, uri, model_ref, table, out, paths, data_hash, promoted, why)
    if promoted:
        promote(model_ref.name, model_ref.version, cfg.promote_alias)
    return {
        "table": table,
        "rows": rows,
        "run_id": run_id,
        "model": model_ref,
        "promoted": promoted,
        "why": why,
        "paths": paths,
        "champion": champion,
    }


def report_header(cfg: EvalConfig, model_ref, champion, rows, manifest, promoted, why) -> list:
    """The report's opening lines: what was scored, on which data, and the promotion."""
    header = [
        f"- model: `{cfg.model}` -> {model_ref.label if model_ref else 'none'}"
        + (f"; champion v{champion} evaluated beside it" if champion else ""),
        f"- data: `{cfg.data}` ({len({r['pair'] for r in rows})} pairs), "
        f"dataset hash `{(manifest or {}).get('config_hash', '')}`",
        f"- methods: {', '.join(cfg.methods)}; K_c = {cfg.pose.top_k}, RANSAC "
        f"{ransac_words(cfg.pose)}; failures count as the identity transform",
    ]
    skipped = (manifest or {}).get("skipped_pairs") or []
    if skipped:
        header.append(
            f"- {len(skipped)} pairs could not be made and were skipped, e.g. "
            f"{skipped[0][0]}: {skipped[0][1]}"
        )
    if cfg.promote:
        verdict = f"{'yes' if promoted else 'no'} ({why or 'not a registry model'})"
        header.append(f"- promotion to @{cfg.promote_alias}: {verdict}")
    return header


def log_run(cfg, uri, model_ref, table, out: Path, paths, data_hash, promoted, why) -> str:
    """One MLflow run: the config, every metric, the report; the model version is tagged with it."""
    use_experiment(cfg.experiment, uri)
    tags = {
        "data": cfg.data,
        "manifest_hash": data_hash,
        "promoted": str(promoted),
        "promotion_reason": why,
    }
    if model_ref is not None:
        tags |= {
            "model_uri": cfg.model,
            "model_name": model_ref.name or "",
            "model_version": str(model_ref.version or ""),
        }
    with mlflow.start_run() as run:
        mlflow.set_tags(tags)
        params = {k: v for k, v in flatten(config_to_dict(cfg)).items() if k != "model"}
        mlflow.log_params({k: str(v)[:500] for k, v in params.items()})
        metrics = {
            f"{p}/{m}/{k}": v
            for p, ms in table.items()
            for m, d in ms.items()
            for k, v in d.items()
        }
        mlflow.log_metrics({metric_name(k): v for k, v in metrics.items()})
        for path in paths:  # the report's own files, not whatever else lives in --out
            sub = path.parent.relative_to(out).as_posix()
            mlflow.log_artifact(str(path), "report" if sub == "." else f"report/{sub}")
    if model_ref is not None and model_ref.name:  # the version points back at its evaluation
        mlflow.MlflowClient().set_model_version_tag(
            model_ref.name, str(model_ref.version), "eval_run_id", run.info.run_id
        )
    return run.info.run_id


def metric_name(key: str) -> str:
    return "".join(c if c.isalnum() or c in "_-./ " else "_" for c in key)


def ransac_words(pose: PoseConfig) -> str:
    if pose.ransac_max_iters in (None, pose.ransac_iters):
        words = f"{pose.ransac_iters} iterations"
    else:
        words = (
            f"rounds of {pose.ransac_iters} iterations up to {pose.ransac_max_iters} "
            f"(confidence {pose.ransac_confidence})"
        )
    if pose.candidate_iters:
        words += (
            f", then the refit on {pose.candidates} candidates per point (up to "
            f"{pose.candidate_iters} rounds at {pose.candidate_threshold:g})"
        )
    if pose.passes > 1:
        words += (
            f"; RoCNet in up to {pose.passes} network passes, each after the first on src "
            "moved by the pose so far, kept while its RANSAC inliers do not fall"
        )
    if pose.fallback == "fpfh":
        words += (
            "; where RoCNet's pose is not reliable, FPFH + RANSAC's where it fits better and "
            f"at least {pose.fallback_min_match_inliers:g} of its own matches fit it"
        )
    else:
        words += "; RoCNet's pose alone (no FPFH fallback)"
    return words


def summary_table(table: dict) -> str:
    return "\n\n".join(
        f"{protocol}\n{markdown_table(methods)}" for protocol, methods in table.items()
    )


# -- the command -----------------------------------------------------------------------------


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.description = (
        "Evaluates --model (models:/NAME@ALIAS, models:/NAME/VERSION or a checkpoint) and the "
        "chosen methods on the same pairs, on Ray actors (RAY_ADDRESS, else a local Ray). "
        "Trailing key=value words override EvalConfig fields, e.g. pairs=64."
    )
    p.add_argument("--config", default=None, help="YAML with EvalConfig fields")
    p.add_argument("--model", help="models:/NAME@ALIAS, models:/NAME/VERSION or a checkpoint")
    p.add_argument("--data", help="shard folder(s) or URL list, or protocols (comma-separated)")
    p.add_argument("--source", nargs="+", metavar="KIND [PATH]", help="source of generated pairs")
    p.add_argument(
        "--methods",
        nargs="+",
        help="rocnet rocnet_svd rocnet_icp icp fpfh_ransac fpfh_ransac_icp fpfh_fgr oracle "
        "(default: rocnet + the Open3D methods)",
    )
    p.add_argument("--out", help="report folder (default runs/evaluate)")
    p.add_argument(
        "--promote",
        action="store_true",
        help="move @champion to the model when it wins on promote_metric",
    )


def cli_overrides(args: argparse.Namespace) -> list[str]:
    """The command line as EvalConfig overrides: the flags win over trailing key=value words
    (which ``--methods`` and ``--source``, taking several words, may have swallowed)."""
    overrides = list(args.override)
    for flag in ("methods", "source"):
        overrides += [w for w in getattr(args, flag) or [] if "=" in w]
    for flag in ("model", "data", "out"):
        if getattr(args, flag):
            overrides.append(f"{flag}={getattr(args, flag)}")
    if args.methods:
        overrides.append(f"methods=[{','.join(w for w in args.methods if '=' not in w)}]")
    if args.source:
        words = [w for w in args.source if "=" not in w]
        if not 1 <= len(words) <= 2:
            raise ValueError(f"--source: expected KIND [PATH], got {' '.join(words)!r}")
        overrides.append(f"source.kind={words[0]}")
        overrides += [f"source.path={words[1]}"] if len(words) == 2 else []
    if args.promote:
        overrides.append("promote=true")
    return overrides


def main(args: argparse.Namespace) -> int:
    cfg = load_config(EvalConfig, args.config, cli_overrides(args))
    result = evaluate(cfg)
    print(summary_table(result["table"]))
    print(f"\nreport: {Path(cfg.out) / 'report.md'}")
    if result["run_id"]:
        print(f"MLflow run: {result['run_id']}")
    if cfg.promote:
        print(f"promotion: {'yes' if result['promoted'] else 'no'} ({result['why']})")
    return 0
