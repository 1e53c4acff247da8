"""The evaluator's Ray actors: each loads the models once and scores pairs one at a time; the
driver keeps two pairs in flight per actor. A pair whose actor (or node) died goes to a new
actor; results are keyed by pair id, so none is lost or counted twice."""

from __future__ import annotations

import sys
from collections.abc import Iterator

import mlflow
import numpy as np
import ray
import torch
from ray.exceptions import RayActorError
from tqdm import tqdm

from pipelines import faults
from rocnet.evaluation import EvalPair, evaluate_pair
from rocnet.model import RoCNet
from rocnet.registry import resolve

MAX_ATTEMPTS = 4  # a pair whose actor died this often fails the run
IN_FLIGHT = 2  # pairs queued per actor


class Evaluator:
    """One Ray actor: loads the models once, then evaluates pairs one at a time."""

    def __init__(self, refs: dict[str, dict], methods, pose, baseline, tracking_uri: str | None):
        torch.set_num_threads(1)  # one actor per CPU: threads inside would only contend
        if tracking_uri:
            mlflow.set_tracking_uri(tracking_uri)
        self.models = {
            role: RoCNet.from_checkpoint(resolve(r["uri"], r.get("cache")).checkpoint)
            for role, r in refs.items()
        }
        self.methods, self.pose, self.baseline = methods, pose, baseline
        self.count = 0
        self.node_id = ray.get_runtime_context().get_node_id()

    def ready(self) -> str:
        """Answers once the models are loaded: the node this actor runs on."""
        return self.node_id

    def evaluate(self, pair: EvalPair, keep_matches: bool) -> list[dict]:
        self.count += 1
        faults.eval_pair(self.count)
        rows = evaluate_pair(
            pair, self.methods, self.models, self.pose, self.baseline, keep_matches
        )
        return [r | {"node_id": self.node_id} for r in rows]


def actor_options(workers: int, device: str) -> dict:
    """One CPU per actor; with device auto or cuda, the actors share the cluster's GPUs."""
    options: dict = {"num_cpus": 1}
    gpus = ray.cluster_resources().get("GPU", 0)
    if device.startswith("cuda") and not gpus:
        raise ValueError(f"pose.device={device}: the Ray cluster has no GPU")
    if device != "cpu" and gpus:
        options["num_gpus"] = min(1.0, gpus / workers)
    if faults.forwarded_env():  # the test hooks reach actors on any node
        options["runtime_env"] = {"env_vars": faults.forwarded_env()}
    return options


def run_pairs(
    pairs: Iterator[EvalPair],
    refs: dict,
    cfg,
    tracking_uri: str | None,
    progress: bool = True,
    total: int | None = None,
) -> tuple[list[dict], list[dict]]:
    """Spread pairs over ``cfg.workers`` actors (``cfg``: an EvalConfig) -> (result rows, the
    first ``cfg.figures`` pairs with their results, for the report's pictures).

    A dead actor's pairs go back in the queue for the live actors, and a replacement actor is
    started; it gets pairs once it is up (on a cluster that lost a node it may never be: the
    others finish the run, and it is dropped at the end)."""
    actor_cls = ray.remote(**actor_options(cfg.workers, cfg.pose.device))(Evaluator)

    def new_actor():
        return actor_cls.remote(refs, cfg.methods, cfg.pose, cfg.baseline, tracking_uri)

    live: list = []
    starting = {}  # ready ping -> actor
    for _ in range(cfg.workers):
        actor = new_actor()
        starting[actor.ready.remote()] = actor
    results: dict[str, list[dict]] = {}
    figures: list[dict] = []
    retry: list[EvalPair] = []
    inflight: dict = {}  # result ref -> (actor, pair)
    source = iter(pairs)
    bar = tqdm(total=total, desc="evaluate", unit="pair", disable=not progress)
    figure_ids: set[str] = set()
    attempts: dict[str, int] = {}
    exhausted = False
    start_failures = 0

    def top_up() -> None:
        """Every live actor gets up to IN_FLIGHT pairs, retried pairs first."""
        nonlocal exhausted
        for actor in live:
            while sum(a is actor for a, _ in inflight.values()) < IN_FLIGHT:
                pair = retry.pop() if retry else None if exhausted else next(source, None)
                if pair is None:
                    exhausted = True
                    return
                keep = len(figure_ids) < cfg.figures and pair.id not in results
                if keep:
                    figure_ids.add(pair.id)
                inflight[actor.evaluate.remote(pair, keep)] = (actor, pair)

    while inflight or retry or not exhausted:
        if not live and not starting:
            raise RuntimeError("evaluate: every actor died and none can be started")
        done, _ = ray.wait([*inflight, *starting], num_returns=1)
        ref = done[0]
        if ref in starting:
            actor = starting.pop(ref)
            try:
                node = ray.get(ref)
                live.append(actor)
                bar.write(f"evaluate: an actor is up on node {node[:12]}", file=sys.stderr)
            except RayActorError as e:  # died while starting (its node, or loading the model)
                start_failures += 1
                if start_failures >= MAX_ATTEMPTS * cfg.workers:
                    raise RuntimeError(f"evaluate: actors keep failing to start ({e})") from e
                retry_actor = new_actor()
                starting[retry_actor.ready.remote()] = retry_actor
            top_up()
            continue
        actor, pair = inflight.pop(ref)
        try:
            rows = ray.get(ref)
        except RayActorError as e:  # the actor (or its node) died: its pairs go to the others
            attempts[pair.id] = attempts.get(pair.id, 0) + 1
            if attempts[pair.id] >= MAX_ATTEMPTS:
                raise RuntimeError(f"pair {pair.id}: its actor died {MAX_ATTEMPTS} times") from e
            bar.write(f"evaluate: an actor died; pair {pair.id} goes to another", file=sys.stderr)
            retry.append(pair)
            if actor in live:
                live.remove(actor)
                replacement = new_actor()
                starting[replacement.ready.remote()] = replacement
        else:
            if pair.id not in results:  # keyed by pair: never counted twice
                results[pair.id] = rows
                bar.update(1)
                if pair.id in figure_ids:
                    figures.append(figure(pair, rows))
        top_up()
    bar.close()
    for a in [*live, *starting.values()]:
        ray.kill(a)
    return [r for rows in results.values() for r in rows], figures


def figure(pair: EvalPair, rows: list[dict]) -> dict:
    """The pair and its first model-based result (else the first method's) for the report."""
    best = next((r for r in rows if "matches" in r), rows[0])
    return {
        "id": f"{pair.id} ({best['method']})",
        "src": pair.src,
        "tgt": pair.tgt,
        "pose": pair.pose,
        "matches": best.get("matches"),
        "transform": np.reshape(best["transform"], (4, 4)),
    }
