import math

import numpy as np
import torch

from rocnet.embedding import NormalAngleEmbedding, normal_angles, sinusoidal_encoding
from rocnet.geometry import apply_transform, random_pose
from rocnet.normals import estimate_normals


def test_sinusoidal_encoding_follows_equation_2():
    dim, tau = 8, math.pi / 12
    theta = torch.tensor([0.0, 1.0])
    g = sinusoidal_encoding(theta, dim, tau)
    assert g.shape == (2, dim)
    for k in range(dim // 2):
        w = 1 / (tau * 10000 ** (2 * k / dim))
        torch.testing.assert_close(g[:, 2 * k], torch.sin(theta * w))
        torch.testing.assert_close(g[:, 2 * k + 1], torch.cos(theta * w))


def test_normal_angles():
    n = torch.tensor([[[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0]]])
    a = normal_angles(n)[0]
    torch.testing.assert_close(a, torch.tensor([[0, 0.5, 1], [0.5, 0, 0.5], [1, 0.5, 0]]) * math.pi)


def test_unsigned_angles_are_those_between_lines():
    n = torch.tensor([[[1.0, 0, 0], [0, 1.0, 0], [-1.0, 0, 0], [-0.6, -0.8, 0]]])
    a = normal_angles(n, signed=False)[0]
    assert float(a.max()) <= math.pi / 2 + 1e-6
    assert float(a[0, 2]) < 1e-3  # opposite normals: one line
    torch.testing.assert_close(a[0, 3], torch.tensor(math.acos(0.6)))
    flipped = n * torch.tensor([[[1.0], [-1], [1], [-1]]])
    torch.testing.assert_close(a, normal_angles(flipped, signed=False)[0])


def test_embedding_is_unchanged_when_the_cloud_moves_rigidly():
    rng = np.random.default_rng(0)
    p = rng.normal(size=(512, 3))
    pts = p / np.linalg.norm(p, axis=1, keepdims=True) * np.array([1.0, 0.6, 0.4])
    pose = random_pose(rng)
    emb = NormalAngleEmbedding(32)

    def embed(x):
        n = torch.from_numpy(estimate_normals(x))[None]
        return emb(normal_angles(n))

    with torch.no_grad():
        torch.testing.assert_close(embed(apply_transform(pts, pose)), embed(pts), atol=2e-3, rtol=0)


def test_table_matches_direct_embedding_on_the_grid():
    emb = NormalAngleEmbedding(16)
    grid = torch.linspace(0, math.pi, 5)
    torch.testing.assert_close(emb.table(5, grid.device, grid.dtype), emb(grid[None, None])[0, 0])
