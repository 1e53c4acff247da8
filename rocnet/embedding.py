"""The normal-angle embedding (paper, equation 2).

For every pair (i, j) of one cloud, theta_ij is the angle between the sign-fixed PCA normals
z_i and z_j (or, with ``normal_angle: unsigned``, between their lines: min(theta, pi - theta),
blind to the sign eq. (1) picks). It is encoded with sinusoids of dimension d,

    g^{2k}   = sin(theta / (tau * 10000^{2k/d})),
    g^{2k+1} = cos(theta / (tau * 10000^{2k/d})),

and projected by the learned W_E: e_ij = g_ij W_E. Because e_ij depends on the pair only through
the scalar theta_ij, it can be tabulated on angle bins over [0, pi] (see ``table``), which is what
the binned attention uses instead of materialising the (B, N, N, d) tensor.
"""

from __future__ import annotations

import math

import torch
from torch import nn


def normal_angles(normals: torch.Tensor, signed: bool = True) -> torch.Tensor:
    """normals: (B, N, 3) unit vectors -> angles (B, N, N) in [0, pi]; with ``signed=False`` the
    angles between the normals' lines, in [0, pi/2], unchanged when any normal flips sign."""
    cos = torch.einsum("bnd,bmd->bnm", normals, normals)
    return torch.arccos((cos if signed else cos.abs()).clamp(-1.0, 1.0))


def sinusoidal_encoding(angles: torch.Tensor, dim: int, tau: float) -> torch.Tensor:
    """angles: (...) -> (..., dim), interleaved sin/cos of eq. (2)."""
    k = torch.arange(0, dim, 2, device=angles.device, dtype=angles.dtype)
    freq = 1.0 / (tau * torch.pow(10000.0, k / dim))  # (dim/2,)
    phase = angles[..., None] * freq  # (..., dim/2)
    return torch.stack([phase.sin(), phase.cos()], dim=-1).flatten(-2)


class NormalAngleEmbedding(nn.Module):
    """theta -> e = g(theta) W_E, shared by every self-attention layer."""

    def __init__(self, dim: int, tau: float = math.pi / 12):
        super().__init__()
        self.dim, self.tau = dim, tau
        self.proj = nn.Linear(dim, dim)  # W_E

    def forward(self, angles: torch.Tensor) -> torch.Tensor:
        """angles: (B, N, N) -> embeddings e_ij: (B, N, N, dim). The exact, memory-heavy form."""
        return self.proj(sinusoidal_encoding(angles, self.dim, self.tau))

    def table(self, bins: int, device: torch.device, dtype: torch.dtype) -> torch.Tensor:
        """Embeddings of ``bins`` angles evenly spaced over [0, pi]: (bins, dim)."""
        grid = torch.linspace(0.0, math.pi, bins, device=device, dtype=dtype)
        return self.proj(sinusoidal_encoding(grid, self.dim, self.tau))
