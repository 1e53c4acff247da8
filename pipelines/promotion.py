"""The promotion rule: when an evaluated model takes the ``@champion`` alias."""

from __future__ import annotations

from rocnet.evaluation import MODEL_METHODS

LOWER_IS_BETTER = ("rmse", "mae", "err", "failures", "seconds")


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
    better = "lower" if lower else "higher"
    why = f"{metric}: model {ours:.4g} {verdict} {rival} {theirs:.4g}"
    return wins, f"{why} ({better} is better; needs {sign})"
