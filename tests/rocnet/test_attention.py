"""The binned attention equals the exact, materialised one: scores and gradients."""

import torch

from rocnet import ModelConfig, RoCNet


def random_inputs(n, m, seed):
    g = torch.Generator().manual_seed(seed)
    src, tgt = torch.randn(1, n, 3, generator=g), torch.randn(1, m, 3, generator=g)
    ns = torch.nn.functional.normalize(torch.randn(1, n, 3, generator=g), dim=-1)
    nt = torch.nn.functional.normalize(torch.randn(1, m, 3, generator=g), dim=-1)
    return src, tgt, ns, nt


def rel_err(a, b):
    return ((a - b).norm() / b.norm()).item()


def test_binned_and_exact_attention_agree_on_scores_and_gradients():
    torch.manual_seed(0)
    model = RoCNet(ModelConfig(dim=32, layers=2, dgcnn_channels=(32, 32), sinkhorn_iters=10))
    inputs = random_inputs(96, 80, seed=1)
    results = {}
    for mode in ("exact", "binned"):
        model.zero_grad()
        out = model(*inputs, mode=mode)
        # A loss that touches every score with a different weight.
        w = torch.linspace(-1, 1, out["scores"].numel()).view_as(out["scores"])
        (out["scores"] * w).sum().backward()
        grads = {k: p.grad.clone() for k, p in model.named_parameters() if p.grad is not None}
        results[mode] = (out["scores"].detach(), out["log_assignment"].detach(), grads)
    exact, binned = results["exact"], results["binned"]
    assert rel_err(binned[0], exact[0]) < 1e-3
    assert rel_err(binned[1], exact[1]) < 1e-3
    assert exact[2].keys() == binned[2].keys()
    assert any("embedding" in k for k in exact[2])  # W_E gets a gradient in both modes
    scale = max(g.norm().item() for g in exact[2].values())
    for k, g in exact[2].items():
        if g.norm() < 1e-6 * scale:
            # Zero by symmetry (a bias added to every key of a query cancels in the softmax):
            # both modes give float noise there.
            assert binned[2][k].norm() < 1e-6 * scale, k
        else:
            assert rel_err(binned[2][k], g) < 1e-3, k


def test_binned_attention_is_the_default_and_depends_on_the_normals():
    torch.manual_seed(0)
    model = RoCNet(ModelConfig(dim=32, layers=1, dgcnn_channels=(32,), sinkhorn_iters=5)).eval()
    assert model.config.attention_mode == "binned"
    src, tgt, ns, nt = random_inputs(64, 64, seed=2)
    with torch.no_grad():
        a = model(src, tgt, ns, nt)["scores"]
        b = model(src, tgt, -ns, nt)["scores"]  # flipping all normals keeps every angle
        c = model(src, tgt, ns.flip(1), nt)["scores"]  # other angles, same points
    torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)
    assert (a - c).abs().max() > 100 * (a - b).abs().max()


def test_inference_path_equals_the_autograd_path():
    """Without autograd the self-attention runs as one fused scaled_dot_product_attention with
    the geometric term as its mask; it must give the outputs of the explicit form."""
    torch.manual_seed(0)
    model = RoCNet(ModelConfig(dim=32, layers=2, dgcnn_channels=(32, 32), sinkhorn_iters=10))
    inputs = random_inputs(120, 90, seed=3)
    for mode in ("binned", "exact"):
        explicit = model(*inputs, mode=mode)["log_assignment"].detach()  # grad enabled
        with torch.inference_mode():
            fused = model(*inputs, mode=mode)["log_assignment"]
        torch.testing.assert_close(fused, explicit, rtol=1e-4, atol=1e-4)
