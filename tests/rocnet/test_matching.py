import torch

from rocnet.matching import dense_assignment, gap_loss, log_sinkhorn, mutual_max


def test_sinkhorn_marginals_include_the_dustbins():
    g = torch.Generator().manual_seed(0)
    n, m = 40, 30
    scores = torch.randn(2, n, m, generator=g) * 3
    p = log_sinkhorn(scores, torch.tensor(0.5), iters=200).exp()  # (B, N+1, M+1)
    torch.testing.assert_close(p[:, :n].sum(-1), torch.ones(2, n), atol=1e-4, rtol=0)
    torch.testing.assert_close(p[:, :, :m].sum(-2), torch.ones(2, m), atol=1e-4, rtol=0)
    torch.testing.assert_close(p[:, n].sum(-1), torch.full((2,), float(m)), atol=1e-3, rtol=0)
    torch.testing.assert_close(p[:, :, m].sum(-1), torch.full((2,), float(n)), atol=1e-3, rtol=0)


def test_sinkhorn_sends_unmatchable_points_to_the_dustbin():
    scores = torch.full((1, 3, 3), -20.0)
    scores[0, 0, 0] = scores[0, 1, 1] = 10.0  # src 2 and tgt 2 match nothing
    match, _ = mutual_max(log_sinkhorn(scores, torch.tensor(0.0), iters=100))
    assert match.tolist() == [[0, 1, -1]]


def test_mutual_max_requires_both_directions():
    la = torch.log(torch.tensor([[[0.6, 0.3, 0.1], [0.7, 0.2, 0.1], [0.1, 0.1, 0.8]]]))
    match, score = mutual_max(la)  # src 0 and 1 both prefer tgt 0; tgt 0 prefers src 1
    assert match.tolist() == [[-1, 0]]
    assert abs(score[0, 1].item() - 0.7) < 1e-6 and score[0, 0].item() == 0


def test_dense_assignment_puts_unmatched_points_in_the_bins():
    gt = dense_assignment(torch.tensor([[0, 1], [2, 0]]), 3, 2)
    assert gt.tolist() == [[0, 1, 0], [0, 0, 1], [1, 0, 0], [0, 0, 0]]


def test_gap_loss_is_zero_for_a_confident_correct_assignment_and_positive_otherwise():
    gt = dense_assignment(torch.tensor([[0, 0], [1, 1]]), 2, 2)[None]
    good = torch.where(gt > 0, 0.0, -5.0)
    assert gap_loss(good, gt).item() == 0.0
    bad = torch.where(gt > 0, -5.0, 0.0)
    assert gap_loss(bad, gt).item() > 1.0
    # Within the margin alpha, a correct but unconfident assignment still costs something.
    close = torch.where(gt > 0, 0.0, -0.2)
    assert gap_loss(close, gt, alpha=0.5).item() > 0


def test_gap_loss_is_finite_on_extreme_log_assignments():
    n = 50
    g = torch.Generator().manual_seed(0)
    scores = (torch.randn(1, n, n, generator=g) * 200).requires_grad_()
    la = log_sinkhorn(scores, torch.tensor(1.0), iters=50)
    gt = dense_assignment(torch.stack([torch.arange(n), torch.arange(n)], 1), n, n)[None]
    loss = gap_loss(la, gt)
    loss.backward()
    assert torch.isfinite(loss) and torch.isfinite(scores.grad).all()
