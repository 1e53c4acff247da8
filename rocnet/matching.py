"""Point matching (paper, section "Point Matching"): dustbin, log-domain Sinkhorn, the gap loss
(equation 6), and the mutual-max hard assignment of section "Pose Estimation".

A log-assignment is (B, N+1, M+1): row N and column M are the dustbins of the unmatched points.
"""

from __future__ import annotations

import torch
from torch.utils.checkpoint import checkpoint

CHECKPOINT_BYTES = 512 * 2**20  # Sinkhorn's saved tensors above this are checkpointed


def _sinkhorn_steps(
    couplings: torch.Tensor,
    u: torch.Tensor,
    v: torch.Tensor,
    log_mu: torch.Tensor,
    log_nu: torch.Tensor,
    steps: int,
) -> tuple[torch.Tensor, torch.Tensor]:
    for _ in range(steps):
        u = log_mu - torch.logsumexp(couplings + v[:, None, :], dim=2)
        v = log_nu - torch.logsumexp(couplings + u[:, :, None], dim=1)
    return u, v


def _couplings_and_marginals(scores: torch.Tensor, bin_score: torch.Tensor):
    """(B, N, M) scores and the dustbin score -> couplings (B, N+1, M+1), log marginals
    (B, N+1), (B, M+1) and the log normaliser, as ``log_sinkhorn`` defines them."""
    b, n, m = scores.shape
    one = scores.new_tensor(1.0)
    bins_col = bin_score.to(scores.dtype).expand(b, n, 1)
    bins_row = bin_score.to(scores.dtype).expand(b, 1, m)
    corner = bin_score.to(scores.dtype).expand(b, 1, 1)
    couplings = torch.cat(
        [torch.cat([scores, bins_col], -1), torch.cat([bins_row, corner], -1)], 1
    )  # (B, N+1, M+1)
    norm = -(one * (n + m)).log()
    log_mu = torch.cat([norm.expand(n), (one * m).log()[None] + norm]).expand(b, -1)
    log_nu = torch.cat([norm.expand(m), (one * n).log()[None] + norm]).expand(b, -1)
    return couplings, log_mu, log_nu, norm


def log_sinkhorn(
    scores: torch.Tensor, bin_score: torch.Tensor, iters: int, checkpoint_every: int = 10
) -> torch.Tensor:
    """SuperGlue's log-domain optimal transport with a dustbin.

    scores: (B, N, M), bin_score: () learnable -> log-assignment (B, N+1, M+1). The marginals
    are 1 for every real point and M (resp. N) for the dustbin row (resp. column), normalised by
    N + M, so the transport plan times (N + M) has rows and columns summing to those marginals.

    Each iteration would keep two (B, N+1, M+1) tensors for backward: 100 iterations are the
    largest memory cost of a training step at large N. Where they would take more than
    ``CHECKPOINT_BYTES``, the iterations under autograd run in checkpointed segments of
    ``checkpoint_every``: only the dual vectors (u, v) are kept between segments, and a segment
    is recomputed during backward.
    """
    couplings, log_mu, log_nu, norm = _couplings_and_marginals(scores, bin_score)
    u, v = torch.zeros_like(log_mu), torch.zeros_like(log_nu)
    # Checkpoint only where keeping every iteration would cost over CHECKPOINT_BYTES: below it,
    # recomputing the segments in backward is a third of Sinkhorn's time for nothing.
    kept = 2 * iters * couplings.numel() * couplings.element_size()
    if (
        torch.is_grad_enabled()
        and couplings.requires_grad
        and checkpoint_every < iters
        and kept > CHECKPOINT_BYTES
    ):
        done = 0
        while done < iters:
            steps = min(checkpoint_every, iters - done)
            u, v = checkpoint(
                _sinkhorn_steps, couplings, u, v, log_mu, log_nu, steps, use_reentrant=False
            )
            done += steps
    else:
        u, v = _sinkhorn_steps(couplings, u, v, log_mu, log_nu, iters)
    return couplings + u[:, :, None] + v[:, None, :] - norm


def sinkhorn(scores: torch.Tensor, bin_score: torch.Tensor, iters: int) -> torch.Tensor:
    """The same iterations and result as ``log_sinkhorn``, computed with two kernels instead
    of two log-sum-exps over (N+1) x (M+1) per iteration.

    log sum_j exp(C_ij + v_j) = r_i + max(v) + log sum_j K_ij exp(v_j - max(v)), with
    K = exp(C - r) for the row maxima r (and the same by columns): the exponentials are taken
    once, each iteration is two matrix-vector products, every exponent is <= 0, and it runs in
    float64, where a term would underflow only 708 nats below its row's largest. Under
    autograd it keeps the two kernels and the (N + M) duals per iteration, not two
    (N+1) x (M+1) tensors per iteration, so it needs no checkpointing. Inputs are cast to
    float64 and the log-assignment comes back in the scores' dtype: (B, N+1, M+1).
    """
    couplings, log_mu, log_nu, norm = _couplings_and_marginals(scores.double(), bin_score)
    row_max = couplings.amax(2).detach()  # (B, N+1)
    col_max = couplings.amax(1).detach()  # (B, M+1)
    k_row = (couplings - row_max[:, :, None]).exp()  # (B, N+1, M+1), entries in (0, 1]
    k_col = (couplings - col_max[:, None, :]).exp()
    u, v = torch.zeros_like(log_mu), torch.zeros_like(log_nu)
    for _ in range(iters):
        v_max = v.amax(1, keepdim=True).detach()
        sums = torch.einsum("bnm,bm->bn", k_row, (v - v_max).exp())
        u = log_mu - row_max - v_max - sums.log()
        u_max = u.amax(1, keepdim=True).detach()
        sums = torch.einsum("bnm,bn->bm", k_col, (u - u_max).exp())
        v = log_nu - col_max - u_max - sums.log()
    return (couplings + u[:, :, None] + v[:, None, :] - norm).to(scores.dtype)


def gap_loss(log_assignment: torch.Tensor, gt: torch.Tensor, alpha: float = 0.5) -> torch.Tensor:
    """Gap loss of eq. (6), computed on the log-assignment itself (never log(exp(.))).

    log_assignment: (B, N+1, M+1); gt: (B, N+1, M+1) binary, one 1 in every real row and column
    (the dustbin for unmatched points). For each real row i with true column c(i):
        log(1 + sum_{n != c(i)} max(log C[i, n] - log C[i, c(i)] + alpha, 0)),
    and the same over the real columns. The sum of eq. (6) also runs over n = c(i), where the
    term is the constant alpha; it is left out so that a perfect assignment costs exactly zero.
    Returns the mean over rows and columns, averaged over the batch.
    """
    gt = gt.to(log_assignment.dtype)
    rows, cols = log_assignment[:, :-1, :], log_assignment[:, :, :-1]
    rows_gt, cols_gt = gt[:, :-1, :], gt[:, :, :-1]
    pos_rows = (rows * rows_gt).sum(-1, keepdim=True)  # (B, N, 1)
    pos_cols = (cols * cols_gt).sum(-2, keepdim=True)  # (B, 1, M)
    gap_rows = ((rows - pos_rows + alpha).clamp_min(0) * (1 - rows_gt)).sum(-1)  # (B, N)
    gap_cols = ((cols - pos_cols + alpha).clamp_min(0) * (1 - cols_gt)).sum(-2)  # (B, M)
    total = torch.log1p(gap_rows).sum(-1) + torch.log1p(gap_cols).sum(-1)
    return (total / (gap_rows.shape[-1] + gap_cols.shape[-1])).mean()


def mutual_max(
    log_assignment: torch.Tensor, dustbins: bool = True
) -> tuple[torch.Tensor, torch.Tensor]:
    """A = A1 * A2: i and j are matched when each is the other's best, dustbins included
    (the paper's rule); with ``dustbins=False`` the best is taken among real points only.

    log_assignment: (B, N+1, M+1) -> match (B, N) index into tgt or -1, and its probability
    (B, N), zero where unmatched.
    """
    real = log_assignment[:, :-1, :-1]
    scores = log_assignment if dustbins else real
    best_col = scores[:, :-1, :].argmax(-1) if dustbins else real.argmax(-1)  # (B, N)
    best_row = scores[:, :, :-1].argmax(-2) if dustbins else real.argmax(-2)  # (B, M)
    n, m = real.shape[1:]
    src = torch.arange(n, device=real.device)[None].expand_as(best_col)
    is_real = best_col < m
    back = best_row.gather(1, best_col.clamp(max=m - 1))
    mutual = is_real & (back == src)
    match = torch.where(mutual, best_col, torch.full_like(best_col, -1))
    score = real.gather(2, best_col.clamp(max=m - 1)[..., None])[..., 0].exp()
    return match, torch.where(mutual, score, torch.zeros_like(score))


def dense_assignment(pairs: torch.Tensor, n: int, m: int) -> torch.Tensor:
    """Ground-truth index pairs (K, 2) -> dense (N+1, M+1) binary matrix, unmatched to the bins."""
    gt = torch.zeros(n + 1, m + 1)
    pairs = pairs.long()
    gt[pairs[:, 0], pairs[:, 1]] = 1.0
    gt[torch.arange(n), m] = (gt[:n, :m].sum(1) == 0).float()
    gt[n, torch.arange(m)] = (gt[:n, :m].sum(0) == 0).float()
    return gt
