"""The evaluation report: Markdown tables in the paper's layout, a per-pair CSV, and PNG figures
(error CDFs, matches as in the paper's Fig. 3, before/after views), all rendered headless with
matplotlib's Agg backend. matplotlib belongs to the pipeline extra, so it is imported when a
figure is drawn (``_plt``), not with this module.

    paths = write_report(out_dir, rows, table, header, figures)
"""

from __future__ import annotations

import csv
import io
import re
from pathlib import Path

import numpy as np

from rocnet.evaluation import recall_by_overlap, recall_by_rotation
from rocnet.geometry import apply_transform
from rocnet.io import atomic_write
from rocnet.metrics import match_inliers

PAPER_COLUMNS = (  # (metric key, header, format)
    ("rmse_r", "RMSE(R)", "{:.3f}"),
    ("mae_r", "MAE(R)", "{:.3f}"),
    ("rmse_t", "RMSE(t)", "{:.4f}"),
    ("mae_t", "MAE(t)", "{:.4f}"),
)
EXTRA_COLUMNS = (
    ("rot_err_median", "median R (deg)", "{:.3f}"),
    ("trans_err_median", "median t", "{:.4f}"),
    ("recall_1deg_0.01", "recall(1deg, 0.01)", "{:.2f}"),
    ("recall_5deg_0.05", "recall(5deg, 0.05)", "{:.2f}"),
    ("recall_5deg_0.05r", "recall(5deg, 0.05r)", "{:.2f}"),
    ("recall_1deg_0.01r", "recall(1deg, 0.01r)", "{:.2f}"),
    ("recall_5deg_0.05r_sym", "recall(5deg, 0.05r) up to symmetry", "{:.2f}"),
    ("kc_inlier_ratio", "K_c inliers", "{:.2f}"),
    ("match_precision", "match precision", "{:.2f}"),
    ("failures", "failures", "{:.0f}"),
    ("seconds_median", "ms / pair", "{:.0f}"),
)
CSV_FIELDS = (
    "pair",
    "protocol",
    "method",
    "success",
    "reason",
    "rot_err",
    "trans_err",
    "seconds",
    "radius",
    "true_rot_deg",
    "overlap",
    "sym_rot_err",
    "sym_trans_err",
    "kc_inlier_ratio",
    "match_correct",
    "match_predicted",
    "match_true",
    "fitness",
    "inlier_rmse",
    "match_inlier_ratio",
    "reliable",
    "network_pass",
    "orientations",
    "pose_source",
    "fallback_match_inliers",
    "node_id",
)


def markdown_table(
    methods: dict[str, dict[str, float]], cols: tuple = PAPER_COLUMNS + EXTRA_COLUMNS
) -> str:
    """{method: metrics} -> one Markdown table, "-" where a metric is missing; by default the
    paper's four columns, then ours. ``cols``: (metric key, header, format) triples."""
    lines = [
        "| method | " + " | ".join(h for _, h, _ in cols) + " |",
        "|---|" + "---:|" * len(cols),
    ]
    for method, m in methods.items():
        cells = []
        for key, _, fmt in cols:
            v = m.get(key)
            if v is None:
                cells.append("-")
            else:
                cells.append(fmt.format(v * 1000 if key == "seconds_median" else v))
        lines.append(f"| {method} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def binned_table(methods: dict[str, dict[str, tuple[float, int]]], unit: str = "") -> str:
    """{method: {bin: (recall, pairs)}} (``evaluation.recall_by``) -> Markdown: one column per
    bin (its name followed by ``unit``), "recall (pairs)" in each cell."""
    bins = list(dict.fromkeys(b for cells in methods.values() for b in cells))
    lines = ["| method | " + " | ".join(f"{b}{unit}" for b in bins) + " |"]
    lines.append("|---|" + "---:|" * len(bins))
    for method, cells in methods.items():
        row = [f"{cells[b][0]:.2f} ({cells[b][1]})" if b in cells else "-" for b in bins]
        lines.append(f"| {method} | " + " | ".join(row) + " |")
    return "\n".join(lines)


def per_pair_csv(rows: list[dict]) -> str:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=CSV_FIELDS, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for r in sorted(rows, key=lambda r: (r["protocol"], r["pair"], r["method"])):
        w.writerow(r)
    return buf.getvalue()


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def cdf_figure(rows: list[dict], protocol: str, path: Path) -> None:
    """Cumulative distributions of rotation and translation errors, one curve per method."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for method in dict.fromkeys(r["method"] for r in rows):
        group = [r for r in rows if r["method"] == method and r["protocol"] == protocol]
        for ax, key in zip(axes, ("rot_err", "trans_err"), strict=True):
            v = np.sort([r[key] for r in group])
            ax.step(v, np.arange(1, len(v) + 1) / len(v), where="post", label=method)
    axes[0].set(xscale="log", xlabel="rotation error (deg)", ylabel="fraction of pairs")
    axes[1].set(xscale="log", xlabel="translation error")
    axes[0].legend(fontsize=8)
    fig.suptitle(f"error CDF, {protocol}")
    fig.tight_layout()
    _save(fig, path)


def _view(points: np.ndarray) -> np.ndarray:
    """A fixed oblique projection (N, 3) -> (N, 2)."""
    a, b = np.deg2rad(30), np.deg2rad(20)
    rz = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    rx = np.array([[1, 0, 0], [0, np.cos(b), -np.sin(b)], [0, np.sin(b), np.cos(b)]])
    return (points @ (rx @ rz).T)[:, [0, 2]]


def matches_figure(src, tgt, matches, pose, threshold: float, path: Path, title: str) -> None:
    """The paper's Fig. 3: src beside tgt, a line per match, green when the true pose takes the
    src point within ``threshold`` times src's radius of its match (0.05 on a unit-sphere
    object, the same fraction on a scan in metres), red otherwise."""
    plt = _plt()
    matches = np.asarray(matches, dtype=int).reshape(-1, 2)
    ok = match_inliers(src, tgt, pose, matches, threshold)
    fig, ax = plt.subplots(figsize=(8, 4))
    _draw_matches(ax, src, tgt, matches, ok)
    ax.set_title(f"{title}: {int(ok.sum())}/{len(ok)} matches correct")
    _save(fig, path)


def _draw_matches(ax, src, tgt, matches: np.ndarray, ok: np.ndarray) -> None:
    """src beside tgt (grey), a line per match (K, 2): green where ``ok``, red elsewhere."""
    a = _view(src - src.mean(0))
    b = _view(tgt - tgt.mean(0))
    b[:, 0] += np.ptp(a[:, 0]) * 1.2 + 1e-9
    ax.scatter(*a.T, s=2, c="0.6")
    ax.scatter(*b.T, s=2, c="0.6")
    for (i, j), good in zip(matches, ok, strict=True):
        ax.plot([a[i, 0], b[j, 0]], [a[i, 1], b[j, 1]], lw=0.4, c="g" if good else "r")
    ax.set_aspect("equal")
    ax.axis("off")


def _draw_before_after(axes, src, tgt, transform, size: float) -> None:
    """Two panels: tgt (orange) with src (blue) as given, and with src moved by ``transform``."""
    for ax, s, name in (
        (axes[0], src, "before"),
        (axes[1], apply_transform(src, transform), "after"),
    ):
        ax.scatter(*_view(tgt).T, s=size, c="tab:orange", label="tgt")
        ax.scatter(*_view(s).T, s=size, c="tab:blue", label="src")
        ax.set_title(name)
        ax.set_aspect("equal")
        ax.axis("off")
    axes[0].legend(loc="lower left", fontsize=8)


def before_after_figure(src, tgt, transform, path: Path, title: str) -> None:
    """src (blue) and tgt (orange) as given, and after src is moved by ``transform``."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(8, 4))
    _draw_before_after(axes, src, tgt, transform, size=2)
    fig.suptitle(title)
    fig.tight_layout()
    _save(fig, path)


def registration_figure(src, tgt, result, path: Path, title: str) -> None:
    """What ``rocnet register --viz`` writes: src (blue) and tgt (orange) before and after the
    result's transform, and the kept matches as lines, green for RANSAC's inliers, red for the
    rest. ``result`` is a RegistrationResult of these clouds."""
    plt = _plt()
    fig, axes = plt.subplots(1, 3, figsize=(13, 4.2), width_ratios=(1, 1, 2))
    _draw_before_after(axes[:2], src, tgt, result.transform, size=1)
    matches = np.stack([result.src_indices, result.tgt_indices], 1)
    _draw_matches(axes[2], src, tgt, matches, np.asarray(result.inliers, bool))
    axes[2].set_title(f"{result.inlier_count}/{result.num_matches} matches kept by RANSAC")
    status = "registered" if result.success else f"no pose ({result.reason})"
    fig.suptitle(
        f"{title}: {status}, fitness {result.fitness:.2f}, inlier RMSE {result.inlier_rmse:.3g}"
    )
    fig.tight_layout()
    _save(fig, path)


def _save(fig, path: Path) -> None:
    with atomic_write(path) as f:
        fig.savefig(f, dpi=100, format="png")
    _plt().close(fig)


def write_report(
    out: str | Path,
    rows: list[dict],
    table: dict[str, dict[str, dict[str, float]]],
    header: list[str],
    figures: list[dict],
    threshold: float = 0.05,
) -> list[Path]:
    """Write ``report.md``, ``pairs.csv``, ``summary.csv`` and the PNGs under ``out``.
    ``figures``: a few pairs as {"id", "src", "tgt", "pose", "matches", "transform"}."""
    out = Path(out)
    (out / "figures").mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    md = ["# RoCNet evaluation", "", *header, ""]
    for protocol, methods in table.items():
        md += [f"## {protocol}", "", markdown_table(methods), ""]
        if protocol != "all":
            png = out / "figures" / f"cdf_{protocol}.png"
            cdf_figure(rows, protocol, png)
            md += [f"![error CDF, {protocol}](figures/{png.name})", ""]
            written.append(png)
    by_rotation = recall_by_rotation(rows)
    if by_rotation:
        md += ["## Recall (5deg, 0.05r) by the true rotation", ""]
        md += ["Pairs binned by the angle of their true rotation; pairs in brackets.", ""]
        for protocol, methods in by_rotation.items():
            md += [f"**{protocol}**", "", binned_table(methods, " deg"), ""]
    by_overlap = recall_by_overlap(rows)
    if by_overlap:
        md += ["## Recall (5deg, 0.05r) by overlap", ""]
        md += [
            "Pairs binned by what the two clouds share under the true pose (the larger of the two "
            "shares of a cloud's points within 0.02 radii, or two point spacings, of the other "
            "cloud: `geometry.scan_overlap`); pairs in brackets.",
            "",
        ]
        for protocol, methods in by_overlap.items():
            md += [f"**{protocol}**", "", binned_table(methods), ""]
    failed = [r for r in rows if not r["success"]]
    if failed:
        md += ["## Failures", "", "Counted in every error metric as the identity transform.", ""]
        reasons: dict[tuple[str, str], int] = {}
        for r in failed:
            key = (r["method"], r["reason"] or "unknown")
            reasons[key] = reasons.get(key, 0) + 1
        md += [f"- {m}: {n} x {reason}" for (m, reason), n in sorted(reasons.items())] + [""]
    if figures:
        md += ["## Examples", ""]
    for f in figures:
        stem = re.sub(r"[^A-Za-z0-9_.-]+", "_", f["id"]).strip("_")
        if f.get("matches") is not None and len(f["matches"]):
            png = out / "figures" / f"matches_{stem}.png"
            matches_figure(f["src"], f["tgt"], f["matches"], f["pose"], threshold, png, f["id"])
            md += [f"![matches {f['id']}](figures/{png.name})"]
            written.append(png)
        png = out / "figures" / f"registration_{stem}.png"
        before_after_figure(f["src"], f["tgt"], f["transform"], png, f["id"])
        md += [f"![registration {f['id']}](figures/{png.name})", ""]
        written.append(png)
    for name, text in (
        ("report.md", "\n".join(md) + "\n"),
        ("pairs.csv", per_pair_csv(rows)),
        ("summary.csv", summary_csv(table)),
    ):
        with atomic_write(out / name) as f:
            f.write(text.encode())
        written.append(out / name)
    return written


def summary_csv(table: dict[str, dict[str, dict[str, float]]]) -> str:
    keys = sorted({k for methods in table.values() for m in methods.values() for k in m})
    lines = ["protocol,method," + ",".join(keys)]
    for protocol, methods in table.items():
        for method, m in methods.items():
            lines.append(f"{protocol},{method}," + ",".join(f"{m.get(k, '')}" for k in keys))
    return "\n".join(lines) + "\n"
