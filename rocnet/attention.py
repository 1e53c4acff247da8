"""Geometric self-attention (paper, equations 3 and 4) and cross-attention (equation 5), with
SuperGlue's attentional propagation around them (residual update through an MLP).

The geometric term of eq. (3) is q_i . (e_ij W_R) with e_ij the normal-angle embedding. Two modes
compute it from the same parameters:

- ``exact`` materialises e_ij W_R, a (B, N, N, d) tensor per layer: the paper's "huge memory
  solicitation".
- ``binned`` (the default) uses that e_ij depends on (i, j) only through theta_ij:
  q_i . (e(theta) W_R) is evaluated for ``bins`` angles over [0, pi] (a (B, H, N, bins) table)
  and linearly interpolated at theta_ij. Memory is O(N^2) and no N x N x d tensor exists.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
import torch.nn.functional as F
from torch import nn


@dataclass
class AngleBins:
    """Where each theta_ij falls in the table: lower and upper bin (B, N, N) and the upper's
    weight (B, N, N). Computed once per cloud and shared by every layer and head."""

    index: torch.Tensor
    upper: torch.Tensor
    weight: torch.Tensor

    @classmethod
    def from_angles(cls, angles: torch.Tensor, bins: int) -> AngleBins:
        pos = angles.clamp(0.0, math.pi) * ((bins - 1) / math.pi)
        index = pos.floor().clamp_(0, bins - 2)
        lower = index.long()
        return cls(index=lower, upper=lower + 1, weight=pos - index)


class GeometricSelfAttention(nn.Module):
    """Multi-head self-attention whose keys carry the normal-angle embedding through W_R."""

    def __init__(self, dim: int, heads: int):
        super().__init__()
        self.heads, self.head_dim = heads, dim // heads
        self.q = nn.Linear(dim, dim)  # W_Q
        self.k = nn.Linear(dim, dim)  # W_K
        self.v = nn.Linear(dim, dim)  # W_V
        self.r = nn.Linear(dim, dim)  # W_R, applied to the embedding e_ij
        self.merge = nn.Linear(dim, dim)

    def _split(self, x: torch.Tensor) -> torch.Tensor:
        """(B, N, D) -> (B, H, N, D/H)."""
        return x.unflatten(-1, (self.heads, self.head_dim)).transpose(1, 2)

    def geometric_term_exact(self, q: torch.Tensor, embedding: torch.Tensor) -> torch.Tensor:
        """q: (B, H, N, Dh), embedding e_ij: (B, N, N, D) -> (B, H, N, N)."""
        r = self.r(embedding).unflatten(-1, (self.heads, self.head_dim))  # (B, N, N, H, Dh)
        return torch.einsum("bhnd,bnmhd->bhnm", q, r)

    def geometric_term_binned(
        self, q: torch.Tensor, table: torch.Tensor, bins: AngleBins
    ) -> torch.Tensor:
        """q: (B, H, N, Dh), table e(theta_k): (K, D), bins of theta_ij -> (B, H, N, N)."""
        r = self.r(table).unflatten(-1, (self.heads, self.head_dim))  # (K, H, Dh)
        per_bin = torch.einsum("bhnd,khd->bhnk", q, r)  # (B, H, N, K)
        shape = (q.shape[0], self.heads, *bins.index.shape[1:])  # (B, H, N, N)
        below = per_bin.gather(-1, bins.index[:, None].expand(shape))  # views, no copies per head
        above = per_bin.gather(-1, bins.upper[:, None].expand(shape))
        return below.lerp_(above, bins.weight[:, None].expand(shape).to(below.dtype))

    def forward(
        self,
        x: torch.Tensor,
        embedding: torch.Tensor | None = None,
        table: torch.Tensor | None = None,
        bins: AngleBins | None = None,
    ) -> torch.Tensor:
        """x: (B, N, D); either ``embedding`` (exact) or ``table`` + ``bins`` -> (B, N, D).

        softmax((q_i . k_j + geo_ij) / sqrt(Dh)) v: without autograd, one fused
        ``scaled_dot_product_attention`` with geo / sqrt(Dh) as its additive mask (no N x N
        logits or probabilities are kept); under autograd the explicit form, whose backward is
        the faster of the two on CPU (docs/benchmarks.md)."""
        q, k, v = self._split(self.q(x)), self._split(self.k(x)), self._split(self.v(x))
        if embedding is not None:
            geo = self.geometric_term_exact(q, embedding)
        else:
            geo = self.geometric_term_binned(q, table, bins)
        scale = 1.0 / math.sqrt(self.head_dim)
        if torch.is_grad_enabled():
            logits = torch.einsum("bhnd,bhmd->bhnm", q, k).add_(geo).mul_(scale)
            out = torch.einsum("bhnm,bhmd->bhnd", logits.softmax(-1), v)
        else:
            out = F.scaled_dot_product_attention(q, k, v, attn_mask=geo.mul_(scale))
        return self.merge(out.transpose(1, 2).flatten(-2))


class CrossAttention(nn.Module):
    """Plain multi-head attention from one cloud (queries) to the other (keys, values)."""

    def __init__(self, dim: int, heads: int):
        super().__init__()
        self.heads = heads
        self.q, self.k, self.v = nn.Linear(dim, dim), nn.Linear(dim, dim), nn.Linear(dim, dim)
        self.merge = nn.Linear(dim, dim)

    def forward(self, x: torch.Tensor, source: torch.Tensor) -> torch.Tensor:
        """x: (B, N, D), source: (B, M, D) -> (B, N, D)."""

        def split(t: torch.Tensor) -> torch.Tensor:
            return t.unflatten(-1, (self.heads, -1)).transpose(1, 2)  # (B, H, *, Dh)

        out = F.scaled_dot_product_attention(
            split(self.q(x)), split(self.k(source)), split(self.v(source))
        )
        return self.merge(out.transpose(1, 2).flatten(-2))


class Propagation(nn.Module):
    """SuperGlue's attentional propagation: x <- x + MLP([x, message])."""

    def __init__(self, dim: int):
        super().__init__()
        self.mlp = nn.Sequential(
            nn.Linear(2 * dim, 2 * dim), nn.LayerNorm(2 * dim), nn.GELU(), nn.Linear(2 * dim, dim)
        )
        nn.init.zeros_(self.mlp[-1].bias)

    def forward(self, x: torch.Tensor, message: torch.Tensor) -> torch.Tensor:
        return x + self.mlp(torch.cat([x, message], dim=-1))
