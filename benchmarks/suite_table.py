"""The model card's comparison tables from runs of ``benchmarks/scan_suite.sh``: per protocol,
the old model's RoCNet row (and its ICP row with ``--old-icp``), the new model's rows, and the
classical rows measured beside the new model on the same pairs.

    python benchmarks/suite_table.py OLD_SUITE_DIR NEW_SUITE_DIR [--names v1 v2]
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
    ("rot_err_median", "median R (deg)", "{:.2f}"),
    ("rmse_r", "RMSE(R)", "{:.2f}"),
    ("pairs", "pairs", "{:.0f}"),
)


def tables(folder: Path) -> dict[str, dict[str, dict]]:
    out: dict[str, dict[str, dict]] = {}
    for path in sorted(folder.glob("*/table.json")):
        for protocol, methods in json.loads(path.read_text()).items():
            if protocol != "all":
                out[f"{path.parent.name}: {protocol}"] = methods
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("old", type=Path)
    ap.add_argument("new", type=Path)
    ap.add_argument("--names", nargs=2, default=["v1", "v2"])
    ap.add_argument("--old-icp", action="store_true", help="also the old run's ICP rows")
    args = ap.parse_args()
    old, new = tables(args.old), tables(args.new)
    for key in new:
        print(f"\n**{key}**\n")
        rows = [(f"RoCNet {args.names[0]}", old[key]["rocnet"])] if key in old else []
        if args.old_icp and key in old:
            rows.append((f"RoCNet {args.names[0]} + ICP", old[key]["rocnet_icp"]))
        rows += [
            (f"RoCNet {args.names[1]}" + (" + ICP" if m == "rocnet_icp" else ""), new[key][m])
            for m in ("rocnet", "rocnet_icp")
            if m in new[key]
        ]
        rows += [
            (label, new[key][m])
            for m, label in (
                ("fpfh_ransac", "FPFH + RANSAC"),
                ("fpfh_ransac_icp", "FPFH + RANSAC + ICP"),
            )
            if m in new[key]
        ]
        print(markdown_table(dict(rows), COLUMNS))


if __name__ == "__main__":
    main()
