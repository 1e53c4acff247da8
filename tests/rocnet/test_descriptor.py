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
