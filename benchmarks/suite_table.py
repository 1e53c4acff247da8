"""The model card's comparison tables from runs of ``benchmarks/scan_suite.sh``: per protocol,
each model's RoCNet row (``register()``'s default: with the FPFH fallback since session 27, the
network alone before) and its network-alone row where the suite ran one (and their ICP rows
with ``--icp-all``), the last model's ICP rows, and the classical rows measured beside the last
model on the same pairs (or in the suite ``--baselines`` names, e.g. beside an older model).

    python benchmarks/suite_table.py SUITE_DIR [SUITE_DIR ...] --names v4 v5u v5 [--icp-all]
        [--baselines SUITE_DIR]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from rocnet.report import markdown_table

COLUMNS = (  # (key, header, format)
    ("kc_inlier_ratio", "K_c inliers", "{:.2f}"),
    ("recall_5deg_0.05r", "recall (5deg, 0.05r)", "{:.2f}"),
    ("recall_1deg_0.01r", "recall (1deg, 0.01r)", "{:.2f}"),
    ("recall_5deg_0.05r_sym", "(5deg, 0.05r) up to symmetry", "{:.2f}"),
    ("rot_err_median", "median R (deg)", "{:.2f}"),
    ("rmse_r", "RMSE(R)", "{:.2f}"),
    ("pairs", "pairs", "{:.0f}"),
)

MODEL_ROWS = {  # the evaluator's model methods that a suite may hold, and their row labels
    "rocnet_alone": " alone",
    "rocnet_alone_icp": " alone + ICP",
    "rocnet": "",
    "rocnet_icp": " + ICP",
    # suites of session 26, when ``rocnet`` was the network alone: the fallback without its gate
    "rocnet_fallback": " + ungated FPFH fallback",
    "rocnet_fallback_icp": " + ungated FPFH fallback + ICP",
}


def tables(folder: Path) -> dict[str, dict[str, dict]]:
    out: dict[str, dict[str, dict]] = {}
    for path in sorted(folder.glob("*/table.json")):
        for protocol, methods in json.loads(path.read_text()).items():
            if protocol != "all":
                out[f"{path.parent.name}: {protocol}"] = methods
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("suites", type=Path, nargs="+", help="oldest first; the last has baselines")
    ap.add_argument("--names", nargs="+", help="one per suite (default v1, v2, ...)")
    ap.add_argument("--icp-all", action="store_true", help="every model's ICP row, not the last's")
    ap.add_argument("--baselines", type=Path, help="the suite with the classical rows (the last)")
    args = ap.parse_args()
    names = args.names or [f"v{i + 1}" for i in range(len(args.suites))]
    if len(names) != len(args.suites):
        ap.error(f"{len(args.suites)} suites but {len(names)} names")
    runs = [tables(folder) for folder in args.suites]
    last = len(runs) - 1
    baselines = tables(args.baselines) if args.baselines else runs[-1]
    for key in runs[-1]:
        print(f"\n**{key}**\n")
        rows = []
        for i, (name, run) in enumerate(zip(names, runs, strict=True)):
            for m, suffix in MODEL_ROWS.items():
                icp = m.endswith("_icp")
                if m in run.get(key, {}) and (not icp or args.icp_all or i == last):
                    rows.append((f"RoCNet {name}{suffix}", run[key][m]))
        rows += [
            (label, baselines[key][m])
            for m, label in (
                ("fpfh_ransac", "FPFH + RANSAC"),
                ("fpfh_ransac_icp", "FPFH + RANSAC + ICP"),
            )
            if m in baselines.get(key, {})
        ]
        print(markdown_table(dict(rows), COLUMNS))


if __name__ == "__main__":
    main()
