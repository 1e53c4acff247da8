"""The DGCNN descriptor (paper, section "Geometrical-based descriptor"; Wang et al. 2019).

EdgeConv layers on a k-nearest-neighbour graph rebuilt in feature space at every layer (the
paper's "dynamic" graph), or, with ``graph="static"``, on the xyz kNN graph of the first layer
reused by every layer, which keeps each descriptor local, as FPFH's are. With ``inputs="ppf"``
the first layer sees no coordinates: its edges are point-pair features (PPFNet; Deng et al.
2018) of the xyz kNN graph, which no rotation or translation changes, so neither does any
descriptor (the attention sees only normal angles, so the whole network is then invariant). Inside,
features are channels-first ``(B, D, N)`` as in the DGCNN reference code; the module's boundary is
channels-last ``(B, N, D)`` like the rest of the network.
"""

from __future__ import annotations

import torch
from torch import nn

from rocnet.precision import full_precision


def knn(x: torch.Tensor, k: int) -> torch.Tensor:
    """x: (B, D, N) -> indices (B, N, k) of each point's k nearest neighbours (itself included),
    in no particular order. Row i ranks -|x_i - x_j|^2 = 2 x_i.x_j - |x_j|^2 - |x_i|^2, and
    |x_i|^2 is the same along the row, so one fused product 2 x_i.x_j - |x_j|^2 ranks it. The
    distances are fp32 whatever the autocast (rocnet.precision): bf16 would reorder them."""
    with full_precision(x.device):
        x = x.float()
        b, _, n = x.shape
        sq = (x * x).sum(1)  # (B, N)
        rank = torch.baddbmm(-sq[:, None, :].expand(b, n, n), x.transpose(1, 2), x, alpha=2)
        return rank.topk(k=min(k, n), dim=-1, sorted=False).indices


def flat_graph(idx: torch.Tensor) -> torch.Tensor:
    """Graph idx (B, N, k) -> (B N k,) row indices into the (B N, C) flattened batch."""
    b, n, _ = idx.shape
    return (idx + torch.arange(b, device=idx.device)[:, None, None] * n).reshape(-1)


def gather(
    values: torch.Tensor, idx: torch.Tensor, flat: torch.Tensor | None = None
) -> torch.Tensor:
    """values: (B, N, C), graph idx (B, N, k) -> each point's neighbours' values (B, N, k, C).
    ``flat``: ``flat_graph(idx)`` where the caller already has it."""
    b, n, c = values.shape
    flat = flat_graph(idx) if flat is None else flat
    return values.reshape(b * n, c).index_select(0, flat).view(*idx.shape, c)


def edge_features(x: torch.Tensor, k: int, idx: torch.Tensor | None = None) -> torch.Tensor:
    """x: (B, D, N) -> EdgeConv input [x_j - x_i, x_i]: (B, 2D, N, k); ``idx`` (B, N, k) is
    the graph, by default the kNN of x itself."""
    idx = knn(x, k) if idx is None else idx  # (B, N, k)
    nbrs = gather(x.transpose(1, 2), idx)  # (B, N, k, D)
    centre = x.transpose(1, 2)[:, :, None, :].expand_as(nbrs)
    return torch.cat([nbrs - centre, centre], dim=-1).permute(0, 3, 1, 2)


class EdgeConv(nn.Module):
    """h(x_i, x_j - x_i) by a shared MLP (1x1 conv, GroupNorm, LeakyReLU), then max over the k
    neighbours.

    Computed without the (B, 2D, N, k) edge tensor. The 1x1 conv is linear, so
    W [x_j - x_i, x_i] = a_j + c_i with a = W_1 x and c = (W_2 - W_1) x per point: two (N, D) x
    (D, C) products instead of one over N k edges. GroupNorm and LeakyReLU are monotone in
    each channel (increasing where the GroupNorm weight is >= 0, decreasing elsewhere), so the
    max over the neighbours of the normalised edges is the normalised max (or min) of a_j over
    them, plus c_i. The GroupNorm statistics over all N k edges come from sums: sum_k a_j (one
    pass), sum_j deg_j a_j^2 with deg_j the times j is a neighbour, and c. Only the gathered
    (B, N, k, C) neighbours of a are ever built. Equal to ``reference`` up to float rounding,
    gradients included (tests/rocnet/test_descriptor.py).
    """

    def __init__(self, in_dim: int, out_dim: int, k: int):
        super().__init__()
        self.k = k
        self.mlp = nn.Sequential(
            nn.Conv2d(2 * in_dim, out_dim, 1, bias=False),
            # GroupNorm instead of DGCNN's BatchNorm: batch-size independent, no train/eval gap.
            nn.GroupNorm(min(8, out_dim), out_dim),
            nn.LeakyReLU(0.2),
        )

    def reference(self, x: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        """The textbook EdgeConv on the materialised edge tensor: (B, D_in, N) -> (B, D_out, N)."""
        return self.mlp(edge_features(x, self.k, idx)).amax(dim=-1)

    def forward(self, x: torch.Tensor, idx: torch.Tensor | None = None) -> torch.Tensor:
        """x: (B, D_in, N), optional graph idx (B, N, k) -> (B, D_out, N)."""
        conv, norm, act = self.mlp
        idx = knn(x, self.k) if idx is None else idx  # (B, N, k)
        b, d, n = x.shape
        k = idx.shape[-1]
        w = conv.weight[:, :, 0, 0]  # (C, 2D): [neighbour - centre, centre]
        pts = x.transpose(1, 2)  # (B, N, D)
        a = pts @ w[:, :d].T  # (B, N, C), the neighbour's part
        c = pts @ (w[:, d:] - w[:, :d]).T  # (B, N, C), the centre's part
        flat = flat_graph(idx)
        nbrs = gather(a, idx, flat)  # (B, N, k, C): a_j
        lo, hi = torch.aminmax(nbrs, dim=2)  # (B, N, C)
        # GroupNorm statistics of the edges a_j + c_i over (channels of a group, N, k), in fp32.
        deg = torch.zeros(b * n, device=x.device, dtype=a.dtype)
        deg = deg.index_add_(0, flat, torch.ones_like(flat, dtype=a.dtype)).view(b, n, 1)
        total = nbrs.sum(2).float()  # (B, N, C): sum_k a_j
        af, cf = a.float(), c.float()
        edge_sum = total.sum(1) + k * cf.sum(1)  # (B, C)
        edge_sq = (deg * af * af).sum(1) + 2 * (cf * total).sum(1) + k * (cf * cf).sum(1)
        groups = norm.num_groups
        count = n * k * (edge_sum.shape[-1] // groups)
        mean = edge_sum.view(b, groups, -1).sum(-1) / count  # (B, G)
        var = (edge_sq.view(b, groups, -1).sum(-1) / count - mean * mean).clamp_min(0)
        scale = norm.weight.view(groups, -1) * torch.rsqrt(var + norm.eps)[..., None]  # (B, G, C/G)
        shift = norm.bias.view(groups, -1) - mean[..., None] * scale
        scale, shift = scale.flatten(1)[:, None, :], shift.flatten(1)[:, None, :]  # (B, 1, C)
        top = torch.where(scale >= 0, hi, lo) + c  # the max over k after the monotone map
        return act(top * scale.to(top.dtype) + shift.to(top.dtype)).transpose(1, 2)


def point_pair_features(
    points: torch.Tensor, normals: torch.Tensor, idx: torch.Tensor, signed: bool = True
) -> torch.Tensor:
    """points, normals: (B, N, 3), graph idx (B, N, k) -> (B, 4, N, k) features of the edge from
    point i to its neighbour j, with d = x_j - x_i:

        [|d|, cos(n_i, d), cos(n_j, d), cos(n_i, n_j)],

    invariant to any rigid motion of the cloud. With ``signed=False`` the cosines are taken in
    absolute value, so that no sign flip of a normal changes them either (eq. (1) flips signs
    between views; docs/method.md). The self edge (d = 0) gets cos(n, d) = 0."""
    with full_precision(points.device):
        points, normals = points.float(), normals.float()
        flat = flat_graph(idx)
        nbr_x, nbr_n = gather(points, idx, flat), gather(normals, idx, flat)  # (B, N, k, 3)
        d = nbr_x - points[:, :, None, :]
        length = d.norm(dim=-1)  # (B, N, k)
        unit = d / length.clamp_min(1e-8)[..., None]
        cosines = torch.stack(
            [
                (normals[:, :, None, :] * unit).sum(-1),
                (nbr_n * unit).sum(-1),
                (normals[:, :, None, :] * nbr_n).sum(-1),
            ],
            dim=1,
        )  # (B, 3, N, k)
        if not signed:
            cosines = cosines.abs()
        return torch.cat([length[:, None], cosines], dim=1)


class PointPairConv(nn.Module):
    """The invariant first layer: a shared MLP on the point-pair features of each edge, then max
    over the k neighbours, as EdgeConv does on [x_j - x_i, x_i]."""

    def __init__(self, out_dim: int, k: int, signed: bool = True):
        super().__init__()
        self.k, self.signed = k, signed
        self.mlp = nn.Sequential(
            nn.Conv2d(4, out_dim, 1, bias=False),
            nn.GroupNorm(min(8, out_dim), out_dim),
            nn.LeakyReLU(0.2),
        )

    def forward(self, points: torch.Tensor, normals: torch.Tensor, idx: torch.Tensor):
        """points, normals: (B, N, 3), xyz graph idx (B, N, k) -> (B, D_out, N)."""
        edges = point_pair_features(points, normals, idx, self.signed)
        return self.mlp(edges.to(self.mlp[0].weight.dtype)).amax(dim=-1)


class DGCNN(nn.Module):
    """Stacked EdgeConvs, their outputs concatenated and projected to ``dim``."""

    def __init__(
        self,
        dim: int,
        channels: tuple[int, ...] = (64, 64, 128, 256),
        k: int = 20,
        graph: str = "dynamic",
        inputs: str = "xyz",
        signed: bool = True,
    ):
        super().__init__()
        self.k, self.graph, self.inputs = k, graph, inputs
        widths = (3, *channels)
        self.convs = nn.ModuleList(
            EdgeConv(i, o, k) for i, o in zip(widths[:-1], widths[1:], strict=True)
        )
        if inputs == "ppf":  # the first EdgeConv on [x_j - x_i, x_i] becomes the invariant one
            self.convs[0] = PointPairConv(channels[0], k, signed)
        self.proj = nn.Sequential(
            nn.Conv1d(sum(channels), 2 * dim, 1, bias=False),
            nn.GroupNorm(min(8, 2 * dim), 2 * dim),
            nn.LeakyReLU(0.2),
            nn.Conv1d(2 * dim, dim, 1),
        )

    def forward(self, points: torch.Tensor, normals: torch.Tensor | None = None) -> torch.Tensor:
        """points: (B, N, 3), and their unit normals (B, N, 3) for ``inputs="ppf"`` ->
        features (B, N, dim)."""
        x = points.transpose(1, 2)  # (B, 3, N)
        xyz_graph = self.graph == "static" or self.inputs == "ppf"
        idx = knn(x, self.k) if xyz_graph else None  # (B, N, k) xyz graph
        outs = []
        for i, conv in enumerate(self.convs):
            if i == 0 and self.inputs == "ppf":
                if normals is None:
                    raise ValueError("a DGCNN with inputs='ppf' needs the points' normals")
                x = conv(points, normals, idx)
            else:
                x = conv(x, idx if self.graph == "static" else None)
            outs.append(x)
        return self.proj(torch.cat(outs, dim=1)).transpose(1, 2)
