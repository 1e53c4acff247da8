"""The DGCNN descriptor: the kNN graph is the true one, and the EdgeConv computed from per-point
products equals the textbook one on the materialised edge tensor, values and gradients."""

import pytest
import torch

from rocnet.descriptor import DGCNN, EdgeConv, knn


def test_knn_returns_each_points_true_nearest_neighbours():
    x = torch.randn(2, 5, 300, generator=torch.Generator().manual_seed(0))  # (B, D, N)
    idx = knn(x, 12)  # (B, N, k)
    dist = torch.cdist(x.transpose(1, 2), x.transpose(1, 2))  # (B, N, N)
    truth = dist.topk(12, dim=-1, largest=False).indices
    assert idx.shape == (2, 300, 12)
    assert torch.equal(idx.sort(-1).values, truth.sort(-1).values)
    assert (idx == torch.arange(300)[None, :, None]).any(-1).all()  # itself included


@pytest.mark.parametrize(("in_dim", "out_dim"), [(3, 16), (16, 32)])
@pytest.mark.parametrize("graph", ["own", "given"])
def test_edgeconv_equals_the_edge_tensor_form_with_gradients(in_dim, out_dim, graph):
    torch.manual_seed(0)
    conv = EdgeConv(in_dim, out_dim, k=10)
    with torch.no_grad():  # GroupNorm weights of both signs: max and min branches both used
        conv.mlp[1].weight.copy_(torch.randn(out_dim))
        conv.mlp[1].bias.copy_(torch.randn(out_dim))
    assert (conv.mlp[1].weight < 0).any() and (conv.mlp[1].weight > 0).any()
    x = torch.randn(2, in_dim, 200, requires_grad=True)
    idx = knn(torch.randn(2, 3, 200), 10) if graph == "given" else None
    fast, ref = conv(x, idx), conv.reference(x, idx)
    assert fast.shape == ref.shape == (2, out_dim, 200)
    torch.testing.assert_close(fast, ref, rtol=1e-4, atol=1e-4)
    w = torch.randn_like(ref)
    params = [x, conv.mlp[0].weight, conv.mlp[1].weight, conv.mlp[1].bias]
    g_fast = torch.autograd.grad((fast * w).sum(), params)
    g_ref = torch.autograd.grad((ref * w).sum(), params)
    for a, b in zip(g_fast, g_ref, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-3, atol=1e-4)


def test_dgcnn_features_do_not_depend_on_the_point_order():
    torch.manual_seed(0)
    net = DGCNN(dim=32, channels=(16, 32), k=8).eval()
    pts = torch.randn(1, 150, 3)
    perm = torch.randperm(150)
    with torch.no_grad():
        a, b = net(pts), net(pts[:, perm])
    torch.testing.assert_close(a[:, perm], b, rtol=1e-4, atol=1e-5)


def test_point_pair_features_are_those_of_each_edge_and_blind_to_pose_and_sign():
    from scipy.spatial.transform import Rotation

    from rocnet.descriptor import point_pair_features

    x = torch.tensor([[[0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [1.0, 0.0, 0.0]]])
    n = torch.tensor([[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]])
    idx = torch.tensor([[[0, 1, 2], [1, 0, 2], [2, 0, 1]]])
    f = point_pair_features(x, n, idx, signed=True)  # (1, 4, 3, 3)
    # edge 0 -> 1: d = (0, 0, 2): |d| = 2, cos(n_0, d) = 1, cos(n_1, d) = 0, cos(n_0, n_1) = 0
    torch.testing.assert_close(f[0, :, 0, 1], torch.tensor([2.0, 1.0, 0.0, 0.0]))
    # edge 0 -> 2: d = (1, 0, 0): cos(n_0, n_2) = -1, and 1 unsigned
    torch.testing.assert_close(f[0, :, 0, 2], torch.tensor([1.0, 0.0, 0.0, -1.0]))
    torch.testing.assert_close(f[0, :, 0, 0], torch.tensor([0.0, 0.0, 0.0, 1.0]))  # self edge
    assert point_pair_features(x, n, idx, signed=False)[0, 3, 0, 2] == 1.0

    g = torch.Generator().manual_seed(0)
    pts = torch.randn(2, 64, 3, generator=g)
    nrm = torch.nn.functional.normalize(torch.randn(2, 64, 3, generator=g), dim=-1)
    graph = knn(pts.transpose(1, 2), 8)
    rot = torch.tensor(Rotation.random(random_state=1).as_matrix()).float()
    flip = torch.where(torch.rand(2, 64, 1, generator=g) < 0.5, -1.0, 1.0)
    moved = point_pair_features(pts @ rot.T - 3.0, nrm @ rot.T * flip, graph, signed=False)
    torch.testing.assert_close(moved, point_pair_features(pts, nrm, graph, signed=False))
