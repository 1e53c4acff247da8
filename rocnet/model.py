"""The RoCNet network (paper, section "Method" and Fig. 1)."""

from __future__ import annotations

import io
import math
from pathlib import Path

import numpy as np
import torch
from torch import nn

from rocnet.attention import AngleBins, CrossAttention, GeometricSelfAttention, Propagation
from rocnet.config import ModelConfig, config_to_dict, from_dict
from rocnet.descriptor import DGCNN
from rocnet.embedding import NormalAngleEmbedding, normal_angles
from rocnet.fpfh import point_fpfh
from rocnet.io import atomic_write
from rocnet.matching import sinkhorn
from rocnet.precision import full_precision


class AttentionLayer(nn.Module):
    """One of the L alternations: geometric self-attention in each cloud, then cross-attention."""

    def __init__(self, dim: int, heads: int):
        super().__init__()
        self.self_attn = GeometricSelfAttention(dim, heads)
        self.cross_attn = CrossAttention(dim, heads)
        self.self_update = Propagation(dim)
        self.cross_update = Propagation(dim)

    @torch.no_grad()
    def start_as_identity(self) -> None:
        """Zero the last linear map of both updates: the layer then returns x and y unchanged,
        so a model deepened by such layers computes what it did before (function-preserving
        growth), and training moves them from there (gradients reach the zeroed weights)."""
        for update in (self.self_update, self.cross_update):
            nn.init.zeros_(update.mlp[-1].weight)
            nn.init.zeros_(update.mlp[-1].bias)

    def forward(self, x: torch.Tensor, y: torch.Tensor, geo_x: dict, geo_y: dict):
        """x: (B, N, D), y: (B, M, D); geo_*: the keyword arguments of the self-attention."""
        x = self.self_update(x, self.self_attn(x, **geo_x))
        y = self.self_update(y, self.self_attn(y, **geo_y))
        mx, my = self.cross_attn(x, y), self.cross_attn(y, x)
        return self.cross_update(x, mx), self.cross_update(y, my)


class LocalFeatures(nn.Module):
    """Beyond the paper (``local_features: fpfh``): each point's FPFH, a classical descriptor
    that no rigid motion changes, mapped to the descriptor width by an MLP whose last layer
    starts at zero, to be added to the DGCNN descriptor. The histograms are computed by Open3D
    on the CPU, without gradients (they are inputs, as the normals are)."""

    WIDTH = 33  # FPFH: three 11-bin histograms

    def __init__(self, dim: int, radii: tuple[float, float]):
        super().__init__()
        self.radii = tuple(radii)
        self.mlp = nn.Sequential(nn.Linear(self.WIDTH, dim), nn.LeakyReLU(0.2), nn.Linear(dim, dim))
        nn.init.zeros_(self.mlp[-1].weight)
        nn.init.zeros_(self.mlp[-1].bias)

    def forward(self, points: torch.Tensor, normals: torch.Tensor) -> torch.Tensor:
        """points, normals: (B, N, 3) -> (B, N, dim)."""
        pts = points.detach().double().cpu().numpy()
        nrm = normals.detach().double().cpu().numpy()
        hist = np.stack([point_fpfh(p, n, self.radii) for p, n in zip(pts, nrm, strict=True)])
        hist = torch.from_numpy(hist).to(points.device, self.mlp[0].weight.dtype)
        return self.mlp(hist)


class RoCNet(nn.Module):
    """RoCNet: matches two point clouds and returns a log-assignment with dustbins.

    1. DGCNN descriptors f^X, f^Y of both clouds (shared weights); from xyz (the paper's) or
       from point-pair features (``dgcnn_input: ppf``, rotation-invariant); with
       ``local_features: fpfh`` each point's FPFH, mapped by an MLP, is added.
    2. Angles between the sign-fixed PCA normals of every pair of points in each cloud, and
       their sinusoidal embedding e_ij = g(theta_ij) W_E (eq. 2).
    3. L times: geometric self-attention inside each cloud (eqs. 3-4), then cross-attention
       between the clouds (eq. 5), each with a residual MLP update.
    4. A final projection, and the score matrix C = h^X . h^Y / sqrt(d) (eq. 7).
    5. A dustbin row and column with one learnable score, and log-domain Sinkhorn.
    """

    def __init__(self, config: ModelConfig | None = None):
        super().__init__()
        self.config = config = config or ModelConfig()
        self.descriptor = DGCNN(
            config.dim,
            tuple(config.dgcnn_channels),
            config.dgcnn_k,
            config.dgcnn_graph,
            config.dgcnn_input,
            signed=config.normal_angle == "signed",
        )
        if config.local_features == "fpfh":
            self.local = LocalFeatures(config.dim, config.fpfh_radii)
        self.embedding = NormalAngleEmbedding(config.dim, config.angle_tau)
        self.layers = nn.ModuleList(
            AttentionLayer(config.dim, config.heads) for _ in range(config.layers)
        )
        self.final_proj = nn.Linear(config.dim, config.dim)
        self.bin_score = nn.Parameter(torch.tensor(float(config.bin_score_init)))

    def _geometry(self, normals: torch.Tensor, mode: str) -> dict:
        with full_precision(normals.device):  # angles and bins in fp32 (rocnet.precision)
            signed = self.config.normal_angle == "signed"
            angles = normal_angles(normals.float(), signed)  # (B, N, N)
            bins = self.config.angle_bins
            where = AngleBins.from_angles(angles, bins) if mode == "binned" else None
        if mode == "exact":
            return {"embedding": self.embedding(angles)}  # (B, N, N, D)
        table = self.embedding.table(bins, normals.device, torch.float32)  # (K, D)
        return {"table": table, "bins": where}

    def forward(
        self,
        src: torch.Tensor,
        tgt: torch.Tensor,
        src_normals: torch.Tensor,
        tgt_normals: torch.Tensor,
        mode: str | None = None,
    ) -> dict[str, torch.Tensor]:
        """src: (B, N, 3), tgt: (B, M, 3), *_normals: unit normals of the same shapes.

        Returns ``log_assignment`` (B, N+1, M+1) and the raw ``scores`` (B, N, M).
        ``mode`` overrides ``config.attention_mode`` ("binned" or "exact").
        """
        mode = mode or self.config.attention_mode
        x = self.descriptor(src, src_normals)  # (B, N, D)
        y = self.descriptor(tgt, tgt_normals)  # (B, M, D)
        if self.config.local_features == "fpfh":
            x, y = x + self.local(src, src_normals), y + self.local(tgt, tgt_normals)
        geo_x, geo_y = self._geometry(src_normals, mode), self._geometry(tgt_normals, mode)
        for layer in self.layers:
            x, y = layer(x, y, geo_x, geo_y)
        hx, hy = self.final_proj(x), self.final_proj(y)
        with full_precision(hx.device):  # scores in fp32, Sinkhorn in float64 (matching.py)
            scores = torch.einsum("bnd,bmd->bnm", hx.float(), hy.float()) / math.sqrt(
                self.config.dim
            )
            log_assignment = sinkhorn(scores, self.bin_score, self.config.sinkhorn_iters)
        return {"log_assignment": log_assignment, "scores": scores}

    # -- checkpoints ---------------------------------------------------------------------------

    @classmethod
    def from_checkpoint(cls, path: str | Path, map_location: str | torch.device = "cpu") -> RoCNet:
        """Load a checkpoint written by ``save_checkpoint`` (``weights_only=True``)."""
        payload = load_checkpoint(path, map_location)
        model = cls(from_dict(ModelConfig, payload["model_config"], where=f"{path}:model_config"))
        try:
            model.load_state_dict(payload["model"])
        except RuntimeError as e:
            raise ValueError(f"checkpoint {path}: weights do not fit its config ({e})") from None
        return model.eval()


def load_checkpoint(path: str | Path, map_location: str | torch.device = "cpu") -> dict:
    """Read a checkpoint safely: tensors and plain containers only, never arbitrary pickles."""
    path = Path(path)
    if not path.is_file():
        raise ValueError(f"checkpoint not found: {path}")
    try:
        payload = torch.load(path, map_location=map_location, weights_only=True)
    except Exception as e:  # noqa: BLE001 - any unpickling failure is a bad file for the user
        raise ValueError(
            f"checkpoint {path}: cannot be loaded safely ({type(e).__name__})"
        ) from None
    if not isinstance(payload, dict) or "model" not in payload or "model_config" not in payload:
        raise ValueError(f"checkpoint {path}: not a rocnet checkpoint (no model/model_config)")
    return payload


def save_checkpoint(path: str | Path, model: RoCNet, **extra) -> None:
    """Write {model, model_config, **extra} atomically (temporary file, then os.replace)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    payload = {"model": model.state_dict(), "model_config": config_to_dict(model.config), **extra}
    buf = io.BytesIO()  # serialised in memory first: a full disk is then a plain OSError from
    torch.save(payload, buf)  # the write below, not an error deep in torch's zip writer
    with atomic_write(path) as f:
        f.write(buf.getbuffer())
