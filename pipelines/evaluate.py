"""``rocnet evaluate``: a registered model (or a checkpoint) against the classical methods, on the
same test pairs in the same run, spread over Ray actors; metrics, a report, an MLflow run.

    rocnet evaluate --model models:/rocnet@candidate --data runs/demo/shards/test
    rocnet evaluate --model models:/rocnet/3 --data partial_noise,low_overlap \\
        --source modelnet_resampled /data/modelnet40_normal_resampled --methods rocnet icp
    rocnet evaluate --model ckpt.pt --data real --source bunny ../shared/data/bunny

``--data`` is a shard folder (or several, comma-separated, or a list file of URLs), or protocol
names for pairs generated on the fly from ``--source`` (``real`` pairs scans with their poses).
Each actor loads the model once. A pair whose actor dies is given to another one; results are
keyed by pair, so none is lost or counted twice. ``RAY_ADDRESS`` and ``MLFLOW_TRACKING_URI``
point it at a cluster and a tracking server.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import json
import os
import signal
import sys
from collections.abc import Iterator
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from datagen.pairs import ALL_PROTOCOLS, ProtocolParams
from pipelines.datagen import SourceConfig
from pipelines.train import _flatten
from rocnet.baselines import BaselineParams
from rocnet.config import PoseConfig, config_hash, config_to_dict, load_config
from rocnet.evaluation import (
    DEFAULT_METHODS,
    MODEL_METHODS,
    EvalPair,
    aggregate,
    check_methods,
    evaluate_pair,
)
from rocnet.io import atomic_write
from rocnet.report import markdown_table, write_report

# Fault-injection hook for tests: "FOLDER:N" makes an actor SIGKILL itself at its N-th pair,
# once per run (a marker in FOLDER remembers it), as a lost node would.
KILL_ENV = "ROCNET_EVAL_KILL_AT"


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
    figures: int = 3  # pairs drawn in the report
    out: str = "runs/evaluate"
    cache: str | None = None  # registry downloads (default: OUT/.models)
    tracking_uri: str = "sqlite:///runs/mlruns.db"  # MLFLOW_TRACKING_URI wins when set
    experiment: str = "rocnet-eval"
    track: bool = True
    promote: bool = False  # move @champion to the model when it wins (see decide_promotion)
    promote_metric: str = "recall_5deg_0.05"
    promote_alias: str = "champion"


LOWER_IS_BETTER = ("rmse", "mae", "err", "failures", "seconds")


# -- test pairs ------------------------------------------------------------------------------


def is_shard_spec(data: str) -> bool:
    first = data.split(",")[0].strip()
    return first not in ALL_PROTOCOLS and (Path(first).exists() or "/" in first or "." in first)


def shard_pairs(spec: str, limit: int | None) -> tuple[Iterator[EvalPair], dict | None]:
    """Pairs from datagen shards, in shard order (a finite, deterministic pass)."""
    from pipelines.train import shard_urls
    from rocnet.data import reader

    urls, manifest = shard_urls(spec)

    def pairs():
        for batch in itertools.islice(reader(urls, batch_size=1, normalize=False), limit):
            meta = batch["meta"][0]
            n, m = batch["src"].shape[1], batch["tgt"].shape[1]
            gt = batch["gt"][0, :n, :m].numpy()
            rows, cols = np.nonzero(gt > 0.5)
            yield EvalPair(
                id=f"{meta.get('shape', '?')}:{meta.get('seed', 0)}:{len(rows)}:{n}",
                protocol=meta.get("protocol", "unknown"), src=batch["src"][0].numpy(),
                tgt=batch["tgt"][0].numpy(), pose=batch["pose"][0].numpy().astype(np.float64),
                corr=np.stack([rows, cols], 1), meta=meta,
            )  # fmt: skip

    return _unique_ids(pairs()), manifest


def _unique_ids(pairs: Iterator[EvalPair]) -> Iterator[EvalPair]:
    seen: dict[str, int] = {}
    for p in pairs:
        k = seen.get(p.id, 0)
        seen[p.id] = k + 1
        if k:
            p.id = f"{p.id}#{k}"
        yield p


def generated_pairs(cfg: EvalConfig) -> tuple[Iterator[EvalPair], dict]:
    """``cfg.pairs`` pairs per protocol from the source, each from its own seeded generator."""
    from datagen.pairs import make_pair
    from datagen.shards import real_pair
    from datagen.sources import load_source, unseen_categories

    protocols = [p.strip() for p in cfg.data.split(",") if p.strip()]
    unknown = [p for p in protocols if p not in ALL_PROTOCOLS]
    if unknown:
        raise ValueError(f"--data: {unknown} is neither a shard folder nor a protocol "
                         f"({', '.join(ALL_PROTOCOLS)})")  # fmt: skip
    s = cfg.source
    shapes, _ = load_source(s.kind, s.path, s.split, count=s.count, seed=s.seed, points=s.points)
    if s.unseen_categories:
        shapes = unseen_categories(shapes, s.split)
    if not shapes:
        raise ValueError(f"--source {s.kind} {s.path or ''}: no usable shapes")
    manifest = {"config_hash": config_hash(s), "source": config_to_dict(s), "protocols": protocols,
                "pairs": cfg.pairs, "seed": cfg.seed}  # fmt: skip

    manifest["skipped_pairs"] = skipped = []

    def pairs():
        for k, protocol in enumerate(protocols):
            for i in range(cfg.pairs):
                rng = np.random.default_rng([cfg.seed, k, i])
                j = i % len(shapes)
                try:
                    if protocol == "real":
                        pair = real_pair(shapes, j, rng, cfg.params)
                    else:
                        pair = make_pair(shapes[j].points, protocol, rng, cfg.params)
                except ValueError as e:  # this shape cannot make this pair: recorded, skipped
                    skipped.append([f"{protocol}:{shapes[j].name}:{i}", str(e)])
                    continue
                yield EvalPair(f"{protocol}:{shapes[j].name}:{i}", protocol, pair.src, pair.tgt,
                               pair.transform, pair.corr, pair.meta)  # fmt: skip

    return pairs(), manifest


def test_pairs(cfg: EvalConfig) -> tuple[Iterator[EvalPair], dict | None]:
    if is_shard_spec(cfg.data):
        return shard_pairs(cfg.data, cfg.max_pairs)
    return generated_pairs(cfg)


# -- the Ray actors ----------------------------------------------------------------------------


def _load_models(refs: dict[str, dict]) -> dict:
    from rocnet.model import RoCNet
    from rocnet.registry import resolve

    return {
        role: RoCNet.from_checkpoint(resolve(r["uri"], r.get("cache")).checkpoint)
        for role, r in refs.items()
    }


class Evaluator:
    """One Ray actor: loads the models once, then evaluates pairs one at a time."""

    def __init__(self, refs: dict[str, dict], methods, pose, baseline, tracking_uri: str | None):
        import torch

        torch.set_num_threads(1)  # one actor per CPU: threads inside would only contend
        if tracking_uri:
            import mlflow

            mlflow.set_tracking_uri(tracking_uri)
        self.models = _load_models(refs)
        self.methods, self.pose, self.baseline = methods, pose, baseline
        self.count = 0

    def evaluate(self, pair: EvalPair, keep_matches: bool) -> list[dict]:
        self.count += 1
        _maybe_die(self.count)
        return evaluate_pair(pair, self.methods, self.models, self.pose, self.baseline,
                             keep_matches)  # fmt: skip


def _maybe_die(count: int) -> None:
    spec = os.environ.get(KILL_ENV)
    if not spec:
        return
    folder, _, at = spec.rpartition(":")
    marker = Path(folder) / "killed"
    if count == int(at) and not marker.exists():
        marker.touch()
        os.kill(os.getpid(), signal.SIGKILL)


def run_pairs(
    pairs: Iterator[EvalPair],
    refs: dict,
    cfg: EvalConfig,
    tracking_uri: str | None,
    progress: bool = True,
    total: int | None = None,
) -> tuple[list[dict], list[dict]]:
    """Spread pairs over ``cfg.workers`` actors (2 in flight each). A pair whose actor died
    goes back in the queue; results are keyed by pair id. -> (rows, figure pairs)."""
    import ray
    from ray.exceptions import RayActorError
    from tqdm import tqdm

    from rocnet.registration import register  # noqa: F401 - fail here, not in every actor

    options: dict = {"num_cpus": 1}
    gpus = ray.cluster_resources().get("GPU", 0)
    if cfg.pose.device.startswith("cuda") and not gpus:
        raise ValueError(f"pose.device={cfg.pose.device}: the Ray cluster has no GPU")
    if cfg.pose.device != "cpu" and gpus:  # auto or cuda: the actors share the GPUs
        options["num_gpus"] = min(1.0, gpus / cfg.workers)
    if os.environ.get(KILL_ENV):  # the test hook reaches actors on any node
        options["runtime_env"] = {"env_vars": {KILL_ENV: os.environ[KILL_ENV]}}
    actor_cls = ray.remote(**options)(Evaluator)

    def new_actor():
        return actor_cls.remote(refs, cfg.methods, cfg.pose, cfg.baseline, tracking_uri)

    actors = [new_actor() for _ in range(cfg.workers)]
    results: dict[str, list[dict]] = {}
    figures: list[dict] = []
    retry: list[EvalPair] = []
    inflight: dict = {}
    source = iter(pairs)
    bar = tqdm(total=total, desc="evaluate", unit="pair", disable=not progress)
    figure_ids: set[str] = set()
    attempts: dict[str, int] = {}

    def submit(actor) -> None:
        pair = retry.pop() if retry else next(source, None)
        if pair is None:
            return
        keep = len(figure_ids) < cfg.figures and pair.id not in results
        if keep:
            figure_ids.add(pair.id)
        inflight[actor.evaluate.remote(pair, keep)] = (actor, pair)

    for actor in actors:
        for _ in range(2):
            submit(actor)
    while inflight:
        done, _ = ray.wait(list(inflight), num_returns=1)
        actor, pair = inflight.pop(done[0])
        try:
            rows = ray.get(done[0])
        except RayActorError as e:  # the actor (or its node) died: a new actor, the pair again
            attempts[pair.id] = attempts.get(pair.id, 0) + 1
            if attempts[pair.id] > 3:
                raise RuntimeError(f"pair {pair.id}: its actor died 4 times") from e
            bar.write(f"evaluate: an actor died; pair {pair.id} goes to another")
            retry.append(pair)
            if actor in actors:
                actors[actors.index(actor)] = actor = new_actor()
            else:
                actor = actors[attempts[pair.id] % len(actors)]
        else:
            if pair.id not in results:  # keyed by pair: never counted twice
                results[pair.id] = rows
                bar.update(1)
                if pair.id in figure_ids:
                    figures.append(_figure(pair, rows))
        submit(actor)
    bar.close()
    for a in actors:
        ray.kill(a)
    return [r for rows in results.values() for r in rows], figures


def _figure(pair: EvalPair, rows: list[dict]) -> dict:
    """The pair and its first model-based result (else the first method's) for the report."""
    best = next((r for r in rows if "matches" in r), rows[0])
    return {
        "id": f"{pair.id} ({best['method']})", "src": pair.src, "tgt": pair.tgt, "pose": pair.pose,
        "matches": best.get("matches"), "transform": np.reshape(best["transform"], (4, 4)),
    }  # fmt: skip


# -- promotion -------------------------------------------------------------------------------


def decide_promotion(table: dict, metric: str, has_champion: bool) -> tuple[bool, str]:
    """The model ("rocnet") wins when it beats the current champion evaluated on the same pairs,
    or, when there is no champion yet, every classical method in the run, on ``metric`` over
    all pairs. -> (promote?, the reason in words)."""
    overall = table.get("all") or next(iter(table.values()))
    if "rocnet" not in overall or metric not in overall["rocnet"]:
        return False, f"no {metric} for the model in this run"
    lower = any(k in metric for k in LOWER_IS_BETTER)
    rivals = ["champion"] if has_champion else [m for m in overall if m not in MODEL_METHODS]
    rivals = [m for m in rivals if m in overall and m != "oracle"]
    if not rivals:
        return False, "nothing to compare with in this run"
    ours = overall["rocnet"][metric]
    best = min if lower else max
    rival = best(rivals, key=lambda m: overall[m][metric])
    theirs = overall[rival][metric]
    wins = ours < theirs if lower else ours > theirs
    sign = "<" if lower else ">"
    verdict = "beats" if wins else "does not beat"
    return wins, (f"{metric}: model {ours:.4g} {verdict} {rival} {theirs:.4g} "
                  f"({'lower' if lower else 'higher'} is better; needs {sign})")  # fmt: skip


# -- the command -----------------------------------------------------------------------------


def _tracking_uri(cfg: EvalConfig) -> str:
    uri = os.environ.get("MLFLOW_TRACKING_URI", cfg.tracking_uri)
    if uri.startswith("sqlite:///"):
        Path(uri[len("sqlite:///") :]).resolve().parent.mkdir(parents=True, exist_ok=True)
    return uri


def evaluate(cfg: EvalConfig, progress: bool = True) -> dict:
    """The whole evaluation. Returns {"table", "rows", "run_id", "model", "promoted", ...}."""
    import ray

    methods = check_methods(cfg.methods)
    uses_model = [m for m in methods if m in MODEL_METHODS]
    if uses_model and not cfg.model:
        raise ValueError(f"--model: needed by methods {uses_model}")
    uri = _tracking_uri(cfg)
    refs, model_ref, champion = {}, None, None
    if cfg.track or str(cfg.model or "").startswith("models:/"):
        import mlflow

        mlflow.set_tracking_uri(uri)
    if cfg.model:
        from rocnet.registry import resolve, resolve_version

        cache = str(Path(cfg.cache or Path(cfg.out) / ".models").resolve())
        model_ref = resolve(cfg.model, cache)  # a clear error for an unknown name/alias/version
        pinned = f"models:/{model_ref.name}/{model_ref.version}" if model_ref.name else cfg.model
        refs["rocnet"] = {"uri": pinned, "cache": cache}
        print(f"evaluate: model {cfg.model} -> {model_ref.label}", file=sys.stderr)
        if model_ref.name and (cfg.promote or "champion" in methods):
            try:
                name, version = resolve_version(f"models:/{model_ref.name}@{cfg.promote_alias}")
                if version != model_ref.version:
                    champion = version
                    refs["champion"] = {"uri": f"models:/{name}/{version}", "cache": cache}
            except ValueError:
                champion = None  # no champion yet
    if champion is not None and "champion" not in methods:
        methods = (*methods, "champion")
    if "champion" in methods and "champion" not in refs:
        methods = tuple(m for m in methods if m != "champion")
    cfg_run = dataclasses.replace(cfg, methods=methods)

    pairs, manifest = test_pairs(cfg_run)
    if is_shard_spec(cfg.data):
        total = (manifest or {}).get("num_samples")
        total = min(total, cfg.max_pairs) if total and cfg.max_pairs else total
    else:
        total = cfg.pairs * len(cfg.data.split(","))
    started = False
    if not ray.is_initialized():
        address = os.environ.get("RAY_ADDRESS")
        ray.init(address=address or None, num_cpus=None if address else max(cfg.workers, 1),
                 include_dashboard=False, log_to_driver=False)  # fmt: skip
        started = True
    try:
        rows, figures = run_pairs(pairs, refs, cfg_run, uri, progress, total)
    finally:
        if started:
            ray.shutdown()
    if not rows:
        raise ValueError(f"--data {cfg.data}: no test pairs")
    table = aggregate(rows)
    promoted, why = False, ""
    if cfg.promote and model_ref is not None and model_ref.name:
        promoted, why = decide_promotion(table, cfg.promote_metric, champion is not None)
    data_hash = (manifest or {}).get("config_hash", "")
    header = [
        f"- model: `{cfg.model}` -> {model_ref.label if model_ref else 'none'}"
        + (f"; champion v{champion} evaluated beside it" if champion else ""),
        f"- data: `{cfg.data}` ({len({r['pair'] for r in rows})} pairs), "
        f"dataset hash `{data_hash}`",
        f"- methods: {', '.join(methods)}; K_c = {cfg.pose.top_k}, RANSAC "
        f"{cfg.pose.ransac_iters} iterations; failures count as the identity transform",
    ]
    skipped = (manifest or {}).get("skipped_pairs") or []
    if skipped:
        header.append(f"- {len(skipped)} pairs could not be made and were skipped, e.g. "
                      f"{skipped[0][0]}: {skipped[0][1]}")  # fmt: skip
    if cfg.promote:
        verdict = f"{'yes' if promoted else 'no'} ({why or 'not a registry model'})"
        header.append(f"- promotion to @{cfg.promote_alias}: {verdict}")
    out = Path(cfg.out)
    paths = write_report(out, rows, table, header, figures)
    with atomic_write(out / "table.json") as f:
        f.write(json.dumps(table, indent=1).encode())
    paths.append(out / "table.json")
    run_id = None
    if cfg.track:
        run_id = _log_run(cfg_run, uri, model_ref, table, out, paths, data_hash, promoted, why)
    if promoted:
        from rocnet.registry import promote

        promote(model_ref.name, model_ref.version, cfg.promote_alias)
    return {"table": table, "rows": rows, "run_id": run_id, "model": model_ref,
            "promoted": promoted, "why": why, "paths": paths, "champion": champion}  # fmt: skip


def _log_run(cfg, uri, model_ref, table, out: Path, paths, data_hash, promoted, why) -> str:
    import mlflow

    mlflow.set_tracking_uri(uri)
    if mlflow.get_experiment_by_name(cfg.experiment) is None:
        artifacts = None
        if uri.startswith("sqlite:///"):
            artifacts = (Path(uri[len("sqlite:///") :]).resolve().parent / "mlartifacts").as_uri()
        mlflow.create_experiment(cfg.experiment, artifact_location=artifacts)
    mlflow.set_experiment(cfg.experiment)
    tags = {"data": cfg.data, "manifest_hash": data_hash, "promoted": str(promoted),
            "promotion_reason": why}  # fmt: skip
    if model_ref is not None:
        tags |= {"model_uri": cfg.model, "model_name": model_ref.name or "",
                 "model_version": str(model_ref.version or "")}  # fmt: skip
    with mlflow.start_run() as run:
        mlflow.set_tags(tags)
        params = {k: v for k, v in _flatten(config_to_dict(cfg)).items() if k != "model"}
        mlflow.log_params({k: str(v)[:500] for k, v in params.items()})
        metrics = {f"{p}/{m}/{k}": v for p, ms in table.items() for m, d in ms.items()
                   for k, v in d.items()}  # fmt: skip
        mlflow.log_metrics({_metric_name(k): v for k, v in metrics.items()})
        for path in paths:  # the report's own files, not whatever else lives in --out
            sub = path.parent.relative_to(out).as_posix()
            mlflow.log_artifact(str(path), "report" if sub == "." else f"report/{sub}")
    if model_ref is not None and model_ref.name:  # the version points back at its evaluation
        mlflow.MlflowClient().set_model_version_tag(
            model_ref.name, str(model_ref.version), "eval_run_id", run.info.run_id
        )
    return run.info.run_id


def _metric_name(key: str) -> str:
    return "".join(c if c.isalnum() or c in "_-./ " else "_" for c in key)


def summary_table(table: dict) -> str:
    return "\n\n".join(f"{protocol}\n{markdown_table(methods)}" for protocol, methods in
                       table.items())  # fmt: skip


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
    overrides = cli_overrides(args)
    cfg = load_config(EvalConfig, args.config, overrides)
    result = evaluate(cfg)
    print(summary_table(result["table"]))
    print(f"\nreport: {Path(cfg.out) / 'report.md'}")
    if result["run_id"]:
        print(f"MLflow run: {result['run_id']}")
    if cfg.promote:
        print(f"promotion: {'yes' if result['promoted'] else 'no'} ({result['why']})")
    return 0


if __name__ == "__main__":
    from rocnet.cli import main as cli_main

    sys.exit(cli_main(["evaluate", *sys.argv[1:]]))
