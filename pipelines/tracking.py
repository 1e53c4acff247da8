"""MLflow for the jobs: one set-up for training and evaluation, and a buffered metrics log.

The tracking URI is ``MLFLOW_TRACKING_URI`` when set, else the job's ``tracking_uri``
(``rocnet.registry.DEFAULT_TRACKING_URI``). With a local sqlite store the artifacts go beside the
database (``mlartifacts/``), not into the working directory.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import mlflow
from mlflow.entities import Metric

from rocnet.registry import sqlite_file, use_experiment

BATCH = 900  # metrics per log_batch call (MLflow's limit is 1,000)


def tracking_uri(configured: str) -> str:
    uri = os.environ.get("MLFLOW_TRACKING_URI", configured)
    if uri.startswith("sqlite:///"):
        sqlite_file(uri).parent.mkdir(parents=True, exist_ok=True)
    return uri


def flatten(d: dict, prefix: str = "") -> dict:
    """Nested config dicts -> {"model.dim": 64, ...}, as MLflow params."""
    out = {}
    for k, v in d.items():
        key = f"{prefix}{k}"
        out.update(flatten(v, key + ".") if isinstance(v, dict) else {key: v})
    return out


def git_commit() -> str:
    """The commit of the code that runs (empty outside a git checkout)."""
    try:
        return subprocess.run(
            ["git", "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=5,
            cwd=Path(__file__).parent,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return ""


class Tracker:
    """One MLflow run whose metrics are buffered: a tracking server that goes away loses none of
    them (they are kept, and stored in checkpoints as ``pending``, until a flush succeeds).

    A resumed run re-runs the steps between its checkpoint and the stop; the run already holds
    the metrics of those it flushed, so ``log`` drops a metric at a step the run has (every step
    once, as a run that never stopped)."""

    def __init__(self, experiment: str, uri: str, run_id: str | None = None, pending=None):
        use_experiment(experiment, uri)
        self.run = mlflow.start_run(run_id=run_id)
        now = int(time.time() * 1000)  # checkpoints of older versions kept (step, metrics)
        self.pending = [tuple(e) if len(e) == 3 else (e[0], now, e[1]) for e in pending or []]
        self.stored: dict[str, int] = {}  # metric -> the last step the run holds
        if run_id is not None:
            client = mlflow.MlflowClient()
            for key in client.get_run(run_id).data.metrics:
                steps = [m.step for m in client.get_metric_history(run_id, key)]
                self.stored[key] = max(steps, default=-1)

    @property
    def run_id(self) -> str:
        return self.run.info.run_id

    def log(self, metrics: dict[str, float], step: int) -> None:
        # Stamped now, not when sent: a batch resent after a lost reply is then identical to
        # the one the server stored, and MLflow drops identical metrics (no duplicate steps).
        metrics = {k: v for k, v in metrics.items() if step > self.stored.get(k, -1)}
        if metrics:
            self.pending.append((step, int(time.time() * 1000), metrics))

    def flush(self) -> bool:
        """Send the buffer; False (and the buffer kept) when the server cannot be reached."""
        if not self.pending:
            return True
        batch = [Metric(k, float(v), t, s) for s, t, m in self.pending for k, v in m.items()]
        try:
            for i in range(0, len(batch), BATCH):
                mlflow.MlflowClient().log_batch(self.run_id, metrics=batch[i : i + BATCH])
        except Exception as e:  # noqa: BLE001 - keep training, keep the metrics
            print(
                f"[rank 0] MLflow unavailable ({type(e).__name__}); {len(self.pending)} "
                "metric steps kept for later",
                file=sys.stderr,
            )
            return False
        self.pending.clear()
        return True

    def log_params(self, params: dict, tags: dict) -> None:
        mlflow.log_params(params)
        mlflow.set_tags(tags)

    def finish(self, config_file: Path, manifest: dict | None, checkpoint: Path) -> None:
        """Wait until every metric is sent, then log the config, the data manifest and the
        final checkpoint as artifacts."""
        while not self.flush():
            time.sleep(5)
        mlflow.log_artifact(str(config_file))
        if manifest is not None:
            mlflow.log_dict(manifest, "manifest.json")
        mlflow.log_artifact(str(checkpoint), "checkpoints")

    def end(self) -> None:
        while not self.flush():
            time.sleep(5)
        mlflow.end_run()
