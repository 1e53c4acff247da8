"""PCA normals with the sign rule of the paper's equation (1) (section "Normal based descriptor").

For each point x_i, the neighbourhood S_i holds the points within ``radius`` (at most ``max_nn``
of them, nearest first). The normal n_i is the eigenvector of the smallest eigenvalue of
Cov(S_i), and it is kept if ``sum_j n_i . (x_i - x_j) >= 0`` over S_i, else flipped.
The search is Open3D's KD-tree (hybrid radius / k search); the rest is vectorised numpy.
"""

from __future__ import annotations

import numpy as np
import open3d as o3d


def neighbourhoods(points: np.ndarray, radius: float, max_nn: int) -> tuple[np.ndarray, np.ndarray]:
    """Hybrid radius search. points: (N, 3) -> indices (N, K) padded with -1, counts (N,);
    K is the largest count (at most ``max_nn``)."""
    tensor = o3d.core.Tensor(np.ascontiguousarray(points, dtype=np.float64))
    nns = o3d.core.nns.NearestNeighborSearch(tensor)
    nns.hybrid_index(radius)
    indices, _, counts = nns.hybrid_search(tensor, radius, max_nn)
    counts = counts.numpy().astype(np.int64)
    width = max(int(counts.max(initial=0)), 1)  # the padding beyond the fullest is dropped
    return indices.numpy()[:, :width].astype(np.int64), counts


def estimate_normals(points: np.ndarray, radius: float = 0.3, max_nn: int = 128) -> np.ndarray:
    """points: (N, 3) -> sign-fixed unit normals (N, 3), float32.

    A point with fewer than 3 neighbours (itself included) has no defined plane; it gets the
    normal of its PCA over whatever it has, which is arbitrary but finite.
    """
    points = np.asarray(points, dtype=np.float64)
    idx, counts = neighbourhoods(points, radius, max_nn)
    idx = np.where(idx >= 0, idx, np.arange(len(points))[:, None])  # padding: the point itself,
    offsets = np.take(points, idx, axis=0) - points[:, None]  # whose x_j - x_i is 0: (N, K, 3)
    n = np.maximum(counts, 1)[:, None].astype(np.float64)  # (N, 1)
    mean = offsets.sum(1) / n  # mean(S_i) - x_i: (N, 3)
    cov = offsets.swapaxes(1, 2) @ offsets / n[..., None] - mean[:, :, None] * mean[:, None, :]
    _, vecs = np.linalg.eigh(cov)  # ascending eigenvalues
    normals = vecs[:, :, 0]  # (N, 3)
    # Eq. (1): sum_j n_i.(x_i - x_j) = -|S_i| n_i.(mean(S_i) - x_i); keep n_i where it is >= 0.
    side = -np.einsum("ni,ni->n", normals, mean)
    normals = np.where((side >= 0)[:, None], normals, -normals)
    return normals.astype(np.float32)
