"""The model card's comparison tables from runs of ``benchmarks/scan_suite.sh``: per protocol,
each model's RoCNet rows and the classical rows (measured on the same pairs in the first run).

    python benchmarks/suite_table.py OLD_SUITE_DIR NEW_SUITE_DIR [--names v1 v2]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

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
    args = ap.parse_args()
    old, new = tables(args.old), tables(args.new)
    for key in new:
        print(f"\n**{key}**\n")
        print("| method | " + " | ".join(h for _, h, _ in COLUMNS) + " |")
        print("|---|" + "---:|" * len(COLUMNS))
        rows = []
        for name, t in zip(args.names, (old.get(key, {}), new[key]), strict=True):
            rows += [(f"RoCNet {name}" + (" + ICP" if m == "rocnet_icp" else ""), t[m])
                     for m in ("rocnet", "rocnet_icp") if m in t]  # fmt: skip
        rows += [(label, new[key][m]) for m, label in (("fpfh_ransac", "FPFH + RANSAC"),
                 ("fpfh_ransac_icp", "FPFH + RANSAC + ICP")) if m in new[key]]  # fmt: skip
        for label, m in rows:
            cells = [fmt.format(m[k]) if k in m else "-" for k, _, fmt in COLUMNS]
            print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
