"""The DGCNN descriptor (paper, section "Geometrical-based descriptor"; Wang et al. 2019).

EdgeConv layers on a k-nearest-neighbour graph rebuilt in feature space at every layer (the
paper's "dynamic" graph), or, with ``graph="static"``, on the xyz kNN graph of the first layer
reused by every layer, which keeps each descriptor local, as FPFH's are. Inside,
features are channels-first ``(B, D, N)`` as in the DGCNN reference code; the module's boundary is
channels-last ``(B, N, D)`` like the rest of the network.
"""

from __future__ import annotations

import torch
from torch import nn

from rocnet.precision import full_precision


def knn(x: torch.Tensor, k: int) -> torch.Tensor:
    """x: (B, D, N) -> indices (B, N, k) of each point's k nearest neighbours (itself included).
    The distances are fp32 whatever the autocast (rocnet.precision): bf16 would reorder them."""
    with full_precision(x.device):
        x = x.float()
        inner = torch.einsum("bdn,bdm->bnm", x, x)
        sq = (x * x).sum(1)  # (B, N)
        neg_dist = 2 * inner - sq[:, :, None] - sq[:, None, :]  # (B, N, N), -|xi - xj|^2
        return neg_dist.topk(k=min(k, x.shape[-1]), dim=-1).indices


def edge_features(x: torch.Tensor, k: int, idx: torch.Tensor | None = None) -> torch.Tensor:
    """x: (B, D, N) -> EdgeConv input [x_j - x_i, x_i]: (B, 2D, N, k); ``idx`` (B, N, k) is
    the graph, by default the kNN of x itself."""
    idx = knn(x, k) if idx is None else idx  # (B, N, k)
    b, d, n = x.shape
    flat = x.transpose(1, 2).reshape(b * n, d)
    offset = torch.arange(b, device=x.device)[:, None, None] * n
    nbrs = flat[(idx + offset).reshape(-1)].view(b, n, -1, d)  # (B, N, k, D)
    centre = x.transpose(1, 2)[:, :, None, :].expand_as(nbrs)
    return torch.cat([nbrs - centre, centre], dim=-1).permute(0, 3, 1, 2)


class EdgeConv(nn.Module):
    """h(x_i, x_j - x_i) by a shared MLP, then max over the k neighbours."""

    def __init__(self, in_dim: int, out_dim: int, k: int):
        super().__init__()
        self.k = k
        self.mlp = nn.Sequential(
            nn.Conv2d(2 * in_dim, out_dim, 1, bias=False),
            # GroupNorm instead of DGCNN's BatchNorm: batch-size independent, no train/eval gap.
            nn.GroupNorm(min(8, out_dim), out_dim),
            nn.LeakyReLU(0.2),
        )

    def forward(self, x: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        """x: (B, D_in, N), optional graph idx (B, N, k) -> (B, D_out, N)."""
        return self.mlp(edge_features(x, self.k, idx)).amax(dim=-1)


class DGCNN(nn.Module):
    """Stacked EdgeConvs, their outputs concatenated and projected to ``dim``."""

    def __init__(
        self,
        dim: int,
        channels: tuple[int, ...] = (64, 64, 128, 256),
        k: int = 20,
        graph: str = "dynamic",
    ):
        super().__init__()
        self.k, self.graph = k, graph
        widths = (3, *channels)
        self.convs = nn.ModuleList(
            EdgeConv(i, o, k) for i, o in zip(widths[:-1], widths[1:], strict=True)
        )
        self.proj = nn.Sequential(
            nn.Conv1d(sum(channels), 2 * dim, 1, bias=False),
            nn.GroupNorm(min(8, 2 * dim), 2 * dim),
            nn.LeakyReLU(0.2),
            nn.Conv1d(2 * dim, dim, 1),
        )

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        """points: (B, N, 3) -> features (B, N, dim)."""
        x = points.transpose(1, 2)  # (B, 3, N)
        idx = knn(x, self.k) if self.graph == "static" else None  # (B, N, k) xyz graph
        outs = []
        for conv in self.convs:
            x = conv(x, idx)
            outs.append(x)
        return self.proj(torch.cat(outs, dim=1)).transpose(1, 2)
