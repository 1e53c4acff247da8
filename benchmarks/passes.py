"""Network passes (``PoseConfig.passes``): ``register()`` with 1, 2 and 3 passes on the same
validation pairs, through the evaluator's own per-pair code (``rocnet.evaluation``). Per set and
setting: recall at (5 deg, 0.05r) and (1 deg, 0.01r), median rotation error, median K_c inlier
ratio, how often each pass was the one kept, and the median time of ``register()`` per pair on
one thread. One Markdown table.

    python benchmarks/passes.py --val scans=runs/scans/shards/val-large-scans --pairs 64
"""

from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import (  # noqa: E402
    add_checkpoint_and_val,
    checkpoint,
    machine,
    print_table,
)

from pipelines.eval_pairs import shard_pairs  # noqa: E402
from rocnet.config import PoseConfig  # noqa: E402
from rocnet.evaluation import aggregate, evaluate_pair  # noqa: E402


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    add_checkpoint_and_val(p, 64, model="rocnet/weights/rocnet-small.pt")
    p.add_argument("--passes", type=int, nargs="+", default=[1, 2, 3])
    args = p.parse_args()
    models = {"rocnet": checkpoint(args.model)}
    rows = []
    for set_name, shards in args.val:
        pairs = list(shard_pairs(shards, args.pairs)[0])
        for n in args.passes:
            pose = PoseConfig(passes=n)
            results = [evaluate_pair(pair, ("rocnet",), models, pose)[0] for pair in pairs]
            m = next(iter(aggregate(results).values()))["rocnet"]
            kept = collections.Counter(r["network_pass"] for r in results)
            rows.append(
                [
                    set_name,
                    n,
                    f"{m['recall_5deg_0.05r']:.3f}",
                    f"{m['recall_1deg_0.01r']:.3f}",
                    f"{m['rot_err_median']:.2f}",
                    f"{m['kc_inlier_ratio']:.2f}",
                    " / ".join(str(kept[k]) for k in range(1, n + 1)),
                    f"{m['seconds_median'] * 1000:.0f}",
                    len(results),
                ]
            )
            print(" ".join(map(str, rows[-1])), flush=True)
    print(f"\nMachine: {machine()}; model {args.model}\n")
    header = ["set", "passes", "recall (5deg, 0.05r)", "recall (1deg, 0.01r)", "median R (deg)"]
    kept_at = " / ".join(str(k) for k in range(1, max(args.passes) + 1))
    header += ["K_c inliers", f"pairs kept at pass {kept_at}", "register() (ms, median)", "pairs"]
    print_table(header, rows)


if __name__ == "__main__":
    main()
