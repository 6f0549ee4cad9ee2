"""Adaptive Monte Carlo (JCGM 101:2008, sec. 7.9): add seeded blocks until the moments are stable."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereo_uq.core.checks import broadcast_mean_cov
from stereo_uq.groundtruth.montecarlo import DEFAULT_GROUPS, BlockStats, MonteCarloMoments, block_statistics, finalise

__all__ = ["AdaptiveResult", "adaptive_moments"]


@dataclass
class AdaptiveResult:
    """Result of :func:`adaptive_moments`.

    Attributes
    ----------
    moments : MonteCarloMoments
    n_samples : (N,) int64
        Samples each point needed (a multiple of the block size).
    converged : (N,) bool
        False where ``max_samples`` was reached first.
    """

    moments: MonteCarloMoments
    n_samples: np.ndarray
    converged: np.ndarray


def adaptive_moments(func, mean, cov, seed, block_size: int, rel_tol: float, max_samples: int,
                     min_blocks: int = 4, n_groups: int = DEFAULT_GROUPS, point_ids=None) -> AdaptiveResult:
    """Adaptive Monte Carlo (JCGM 101:2008, sec. 7.9): add blocks until the estimates are stable.

    Each block of ``block_size`` samples plays the role of one of JCGM 101's
    sequences. After ``h >= min_blocks`` blocks, let ``s_q`` be the standard
    deviation of the ``h`` block estimates of a reported quantity ``q`` (each
    mean component and each covariance element); stop when
    ``2 s_q / sqrt(h) <= delta_q`` for every ``q``, with the numerical tolerance
    ``delta_q = rel_tol * sigma_j`` for the mean of component ``j`` and
    ``rel_tol * sigma_j * sigma_k`` for covariance element ``(j, k)``. Blocks
    are those of :func:`block_statistics` (same seeds), so the result equals a
    fixed-size run of the same number of samples.

    Returns
    -------
    AdaptiveResult
    """
    if not rel_tol > 0:
        raise ValueError(f"rel_tol must be > 0, got {rel_tol!r}")
    mu, S = broadcast_mean_cov(mean, cov)
    N = mu.shape[0]
    K_max = -(-int(max_samples) // int(block_size))
    if K_max < max(2, min_blocks):
        raise ValueError(f"max_samples = {max_samples} allows fewer than {max(2, min_blocks)} blocks of {block_size}")
    n_total = K_max * int(block_size)
    point_ids = np.arange(N) if point_ids is None else np.asarray(point_ids, dtype=np.int64)
    per_point, used, conv = [], np.zeros(N, np.int64), np.zeros(N, bool)
    for i in range(N):
        parts = []
        for k in range(K_max):
            parts.append(block_statistics(func, mu[i:i + 1], S[i:i + 1], n_total, seed, block_size,
                                          blocks=[k], point_ids=point_ids[i:i + 1]))
            h = k + 1
            if h < max(2, min_blocks):
                continue
            st = BlockStats.concat(parts)
            c = st.count[0]
            bm = st.mean[0]  # (h, m)
            bc = st.m2[0] / np.maximum(c - 1, 1)[:, None, None]  # block covariances
            sd = np.sqrt(np.clip(np.diagonal(bc.mean(0)), 0, None))
            ok_mean = 2 * bm.std(0, ddof=1) / np.sqrt(h) <= rel_tol * sd
            ok_cov = 2 * bc.std(0, ddof=1) / np.sqrt(h) <= rel_tol * np.outer(sd, sd)
            if ok_mean.all() and ok_cov.all():
                conv[i] = True
                break
        per_point.append(BlockStats.concat(parts))
        used[i] = int(per_point[-1].blocks.size) * int(block_size)
    # every point has blocks 0..h_i-1; finalise each separately and stack
    res = [finalise(p, n_groups) for p in per_point]
    stack = lambda name: np.concatenate([getattr(r, name) for r in res])  # noqa: E731
    loo = (res[0].loo_mean, res[0].loo_cov) if N == 1 else (None, None)
    moments_ = MonteCarloMoments(stack("mean"), stack("cov"), stack("mean_se"), stack("cov_se"),
                                 stack("n_used"), stack("n_rejected"), *loo, stack("std_se"))
    return AdaptiveResult(moments_, used, conv)
