"""Exact against binned attention: time and peak memory of one training step (forward, gap
loss, backward, Adam) of the paper-config RoCNet (d = 96, L = 6, 4 heads) at N = M points,
batch 1, on CPU. Reported for the whole network and for the attention stack alone (normal-angle
embedding plus the L self/cross layers, forward and backward), which is the part the mode changes.

Each (mode, N) runs in a fresh subprocess so that its peak resident memory (ru_maxrss) is its
own; the figure reported is the peak minus the resident size before the step.

    python benchmarks/attention.py [--sizes 256 512 768 1024 2048] [--repeat 3]
"""

from __future__ import annotations

import argparse
import json
import resource
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from common import machine, median_time  # noqa: E402

# The exact mode holds several (N, N, d) float tensors per layer for backward: past this size it
# does not fit in 24 GiB, so it is not run (the binned mode is).
EXACT_MAX_N = 1024


def rss_mib() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def one(mode: str, n: int, repeat: int) -> dict:
    import torch

    from rocnet import ModelConfig, RoCNet
    from rocnet.matching import dense_assignment, gap_loss

    torch.manual_seed(0)
    model = RoCNet(ModelConfig(attention_mode=mode))
    opt = torch.optim.Adam(model.parameters(), lr=1e-4)
    g = torch.Generator().manual_seed(0)
    src, tgt = torch.randn(1, n, 3, generator=g), torch.randn(1, n, 3, generator=g)
    ns = torch.nn.functional.normalize(torch.randn(1, n, 3, generator=g), dim=-1)
    nt = torch.nn.functional.normalize(torch.randn(1, n, 3, generator=g), dim=-1)
    gt = dense_assignment(torch.stack([torch.arange(n)] * 2, 1), n, n)[None]

    def step():
        loss = gap_loss(model(src, tgt, ns, nt)["log_assignment"], gt)
        opt.zero_grad()
        loss.backward()
        opt.step()

    def infer():
        with torch.inference_mode():
            model(src, tgt, ns, nt)

    feats = torch.randn(1, n, model.config.dim, generator=g, requires_grad=True)

    def attention():
        gx, gy = model._geometry(ns, mode), model._geometry(nt, mode)
        x, y = feats, feats
        for layer in model.layers:
            x, y = layer(x, y, gx, gy)
        (x.sum() + y.sum()).backward()

    base = rss_mib()
    train_s = median_time(step, repeat=repeat)
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024  # KiB -> MiB
    attention_s = median_time(attention, repeat=repeat)
    infer_s = median_time(infer, repeat=repeat)
    return {
        "mode": mode,
        "n": n,
        "train_s": train_s,
        "attention_s": attention_s,
        "infer_s": infer_s,
        "peak_mib": peak - base,
    }


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--sizes", type=int, nargs="+", default=[256, 512, 768, 1024, 2048])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--one", nargs=2, metavar=("MODE", "N"), help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.one:
        print(json.dumps(one(args.one[0], int(args.one[1]), args.repeat)))
        return
    rows = {}
    for n in args.sizes:
        for mode in ("binned", "exact"):
            if mode == "exact" and n > EXACT_MAX_N:
                continue
            cmd = [sys.executable, __file__, "--one", mode, str(n), "--repeat", str(args.repeat)]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True)
            rows[mode, n] = json.loads(out.stdout.strip().splitlines()[-1])
            print(rows[mode, n], file=sys.stderr)
    print(f"Machine: {machine()}\n")
    print(
        "| N | attention step, exact / binned (s) | ratio | full step, exact / binned (s) "
        "| ratio | peak step memory, exact / binned (MiB) | inference, exact / binned (s) |"
    )
    print("|---|---|---|---|---|---|---|")
    for n in args.sizes:
        b, e = rows[("binned", n)], rows.get(("exact", n))
        if e is None:
            print(
                f"| {n} | not run / {b['attention_s']:.2f} | | not run / {b['train_s']:.2f} | "
                f"| not run / {b['peak_mib']:.0f} | not run / {b['infer_s']:.2f} |"
            )
            continue
        print(
            f"| {n} | {e['attention_s']:.2f} / {b['attention_s']:.2f} "
            f"| {e['attention_s'] / b['attention_s']:.1f}x "
            f"| {e['train_s']:.2f} / {b['train_s']:.2f} | {e['train_s'] / b['train_s']:.1f}x "
            f"| {e['peak_mib']:.0f} / {b['peak_mib']:.0f} "
            f"| {e['infer_s']:.2f} / {b['infer_s']:.2f} |"
        )
    print(f"\n(exact is not run above N = {EXACT_MAX_N}: it does not fit in this machine's memory)")


if __name__ == "__main__":
    main()
