"""The precision policy, in one place: which matmuls run in bf16, and what stays fp32.

``precision`` is ``"fp32"``, ``"bf16"`` or ``"auto"``. ``auto`` means bf16 autocast on CUDA
devices that support it, and fp32 on CPUs: on the AMX / AVX512-bf16 Xeon these defaults were
measured on, bf16 autocast made neither inference nor training of this model faster
(docs/benchmarks.md: the casts cost what the faster matmuls save at these sizes). ``bf16``
forces it on a CPU with native bf16 (AMX or AVX512-bf16, read from the CPU's flags) and is
refused on one without, where it would be emulated. Training, validation, ``register()``, the
registry model and the evaluator all call ``autocast``.

Under autocast the learned layers (DGCNN's convolutions, attention, MLPs) run in bf16. The
geometry never does: the normal angles and their bins, the DGCNN kNN distances and Sinkhorn
(float64) run inside ``full_precision`` (autocast off, inputs cast up), and PCA normals, RANSAC
and Kabsch are numpy float64 outside the network. bf16 keeps 8 bits of mantissa: angles under
about 3.6 degrees would become 0, and a bin index near 1,022 would round to 1,024 (past the
table: the crash this module fixed).
"""

from __future__ import annotations

import contextlib
import functools
from pathlib import Path

import torch

PRECISIONS = ("fp32", "bf16", "auto")
DEVICES = ("auto", "cpu", "cuda")


def resolve_device(name: str) -> torch.device:
    """``auto`` -> CUDA when this process sees a GPU, else the CPU; ``cuda`` without one is a
    ValueError that says so (also ``cuda:1``-style names)."""
    kind = name.split(":")[0]
    if kind not in DEVICES:
        raise ValueError(f"device: {name!r} is not one of {', '.join(DEVICES)}")
    if kind == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if kind == "cuda" and not torch.cuda.is_available():
        raise ValueError(
            f"device: {name} asked, but this process sees no CUDA GPU (torch {torch.__version__})"
        )
    return torch.device(name)


@functools.cache
def cpu_has_bf16() -> bool:
    """True when this CPU multiplies bf16 natively (AMX or AVX512-bf16 in /proc/cpuinfo)."""
    try:
        text = Path("/proc/cpuinfo").read_text()
    except OSError:  # not Linux: no flags to read, so no assumption
        return False
    flags = next(
        (ln.split(":", 1)[1].split() for ln in text.splitlines() if ln.startswith("flags")), []
    )
    return "amx_bf16" in flags or "avx512_bf16" in flags


def use_bf16(precision: str, device: torch.device | str) -> bool:
    """Resolve ``precision`` for ``device``; ValueError for an unknown name, or for bf16 asked
    on a device without native bf16."""
    if precision not in PRECISIONS:
        raise ValueError(f"precision: {precision!r} is not one of {', '.join(PRECISIONS)}")
    device = torch.device(device)
    native = torch.cuda.is_bf16_supported() if device.type == "cuda" else cpu_has_bf16()
    if precision == "bf16" and not native:
        raise ValueError(f"precision: bf16 asked, but {device.type} has no native bf16 here")
    if precision == "auto":
        return device.type == "cuda" and native
    return precision == "bf16"


def autocast(precision: str, device: torch.device | str):
    """The context that runs a forward pass at ``precision`` on ``device``."""
    device = torch.device(device)
    if not use_bf16(precision, device):
        return contextlib.nullcontext()
    return torch.autocast(device.type, dtype=torch.bfloat16)


def full_precision(device: torch.device | str):
    """Autocast off: what runs inside is fp32 (its inputs must be cast with ``.float()``)."""
    return torch.autocast(torch.device(device).type, enabled=False)
