"""Many registrations in one call: pairs from a CSV, or consecutive scans of a folder.

Each pair gives one JSON line, written to ``OUT_DIR/results.jsonl`` as it is done (and printed).
A pair whose file cannot be read is reported on its line with the reason and the batch goes on.
A rerun reads that file and skips the pairs already registered (a pair that failed to read is
tried again). The model is loaded once.
"""

from __future__ import annotations

import csv
import json
from collections.abc import Iterator
from pathlib import Path

from tqdm import tqdm

from rocnet.config import PoseConfig
from rocnet.io import SUPPORTED, read_points
from rocnet.registration import register

RESULTS = "results.jsonl"


def pairs_from_csv(path: str | Path) -> list[tuple[str, str]]:
    """A CSV with a header naming ``src`` and ``tgt`` columns -> [(src, tgt)]; relative paths
    are taken from the CSV's folder."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: file not found")
    with path.open(newline="") as f:
        rows = list(csv.DictReader(f))
    if not rows or not {"src", "tgt"} <= set(rows[0]):
        raise ValueError(f"{path}: expected a header with 'src' and 'tgt' columns")
    base = path.parent
    return [(str(base / r["src"].strip()), str(base / r["tgt"].strip())) for r in rows]


def pairs_from_folder(folder: str | Path) -> list[tuple[str, str]]:
    """The point files of ``folder`` in name order -> each scan onto the one before it:
    [(scan_1, scan_0), (scan_2, scan_1), ...], as odometry registers a sequence."""
    folder = Path(folder)
    if not folder.is_dir():
        raise ValueError(f"{folder}: not a folder")
    scans = sorted(p for p in folder.iterdir() if p.suffix.lower() in SUPPORTED and p.is_file())
    if len(scans) < 2:
        raise ValueError(f"{folder}: {len(scans)} point file(s); a sequence needs at least 2")
    return [(str(b), str(a)) for a, b in zip(scans[:-1], scans[1:], strict=True)]


def done_pairs(out_dir: Path) -> set[tuple[str, str]]:
    """The (src, tgt) pairs that ``results.jsonl`` already holds a registration for."""
    path = out_dir / RESULTS
    if not path.is_file():
        return set()
    done = set()
    for line in path.read_text().splitlines():
        try:
            row = json.loads(line)
        except json.JSONDecodeError:  # a line cut short by a kill: that pair runs again
            continue
        if "transform" in row:
            done.add((row["src"], row["tgt"]))
    return done


def run_batch(
    pairs: list[tuple[str, str]],
    out_dir: str | Path,
    model,
    pose: PoseConfig,
    progress: bool = True,
) -> Iterator[dict]:
    """Register every pair not yet in ``out_dir/results.jsonl``; yields each new JSON row
    (``{"src", "tgt", ...}`` with the result, or with ``"error"``) after appending it."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    done = done_pairs(out_dir)
    todo = [p for p in pairs if p not in done]
    with (out_dir / RESULTS).open("a") as results:
        for src, tgt in tqdm(todo, desc="register", unit="pair", disable=not progress):
            row: dict = {"src": src, "tgt": tgt}
            try:
                a, b = read_points(src), read_points(tgt)
                row.update(register(a, b, model, pose=pose, names=(src, tgt)).to_dict())
            except ValueError as e:
                row["error"] = " ".join(str(e).splitlines())
            results.write(json.dumps(row) + "\n")
            results.flush()
            yield row
