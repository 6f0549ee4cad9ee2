"""Mergeable per-block Monte Carlo statistics, and the moments and jackknife errors made from them.

A block's statistics are ``(count, rejected, mean, M2)``, ``M2`` the sum of
outer products of deviations from the block mean (:mod:`stereo_uq.montecarlo`
draws and reduces the blocks). Blocks are merged in increasing block order by
the exact pairwise update of Chan, Golub & LeVeque (1979), so a merged result
does not depend on which blocks were computed together (a shard, a job).

Uncertainty of everything derived from the moments is estimated by a
delete-a-group jackknife over ``G`` fixed groups of blocks (block ``k`` belongs
to group ``k mod G``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = [
    "BlockStats",
    "MonteCarloMoments",
    "concat_by_block",
    "merge_blocks",
    "group_blocks",
    "finalise",
    "from_estimates",
    "leave_one_out",
    "jackknife_se",
    "DEFAULT_GROUPS",
    "DEFAULT_UNSTABLE_REL_SE",
]

DEFAULT_GROUPS = 16
#: Default of :meth:`MonteCarloMoments.depth_variance_unstable` (config key metrics.unstable_rel_se).
DEFAULT_UNSTABLE_REL_SE = 0.1


@dataclass
class BlockStats:
    """Per-point, per-block (or per-group) mergeable statistics.

    Attributes
    ----------
    blocks : ndarray, shape (K,)
        Block (or group) indices, increasing.
    count : ndarray, shape (N, K), int64
        Accepted samples.
    rejected : ndarray, shape (N, K), int64
        Rejected samples (non-finite output).
    mean : ndarray, shape (N, K, m)
    m2 : ndarray, shape (N, K, m, m)
        Sums of outer products of deviations from the block mean.
    """

    blocks: np.ndarray
    count: np.ndarray
    rejected: np.ndarray
    mean: np.ndarray
    m2: np.ndarray

    def select(self, mask_or_index) -> BlockStats:
        """A subset of blocks (columns)."""
        j = mask_or_index
        return BlockStats(self.blocks[j], self.count[:, j], self.rejected[:, j], self.mean[:, j], self.m2[:, j])

    @staticmethod
    def concat(parts: list[BlockStats]) -> BlockStats:
        """Concatenate along the block axis and sort by block index; duplicate blocks are an error."""
        return BlockStats(*concat_by_block(parts, ("count", "rejected", "mean", "m2")))


def concat_by_block(parts: list, fields: tuple[str, ...]) -> tuple:
    """``(blocks, *arrays)`` of per-block statistics ``parts`` (each with ``blocks (K,)`` and arrays ``(N, K, ...)``
    named ``fields``) concatenated along the block axis and sorted by block; a block in two parts is an error."""
    blocks = np.concatenate([p.blocks for p in parts])
    order = np.argsort(blocks, kind="stable")
    if np.any(np.diff(blocks[order]) == 0):
        raise ValueError("the same block appears in more than one part")
    return (blocks[order], *(np.concatenate([getattr(p, f) for p in parts], axis=1)[:, order] for f in fields))


def _merge_pair(na, ma, Ma, nb, mb, Mb):
    n = na + nb
    safe = np.where(n > 0, n, 1)
    delta = mb - ma
    fb = (nb / safe)[..., None]
    mean = ma + delta * fb
    M = Ma + Mb + delta[..., :, None] * delta[..., None, :] * (na * nb / safe)[..., None, None]
    return n, mean, M


def merge_blocks(stats: BlockStats) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Merge all blocks of ``stats`` in block order (Chan et al. 1979).

    Returns
    -------
    count : (N,) int64, rejected : (N,) int64, mean : (N, m), m2 : (N, m, m)
    """
    N, K = stats.count.shape
    m = stats.mean.shape[2]
    n = np.zeros(N, np.int64)
    mean = np.zeros((N, m))
    M = np.zeros((N, m, m))
    for j in range(K):
        n, mean, M = _merge_pair(n, mean, M, stats.count[:, j], stats.mean[:, j], stats.m2[:, j])
    return n, stats.rejected.sum(axis=1), mean, M


def group_blocks(stats: BlockStats, n_groups: int = DEFAULT_GROUPS) -> BlockStats:
    """Merge blocks into ``G = min(n_groups, K)`` groups, block ``k`` -> group ``k mod G``."""
    K = stats.blocks.size
    G = max(1, min(int(n_groups), K))
    parts = []
    for g in range(G):
        sub = stats.select(stats.blocks % G == g)
        n, r, mean, M = merge_blocks(sub)
        parts.append(BlockStats(np.array([g]), n[:, None], r[:, None], mean[:, None], M[:, None]))
    return BlockStats.concat(parts)


@dataclass
class MonteCarloMoments:
    """Monte Carlo moments of y for N points.

    Attributes
    ----------
    mean : (N, m)
    cov : (N, m, m)
        Unbiased sample covariance (denominator ``n_used - 1``).
    mean_se : (N, m)
        Standard errors of ``mean``: ``sqrt(diag(cov) / n_used)``.
    cov_se : (N, m, m)
        Jackknife standard errors of ``cov`` over the block groups.
    n_used, n_rejected : (N,) int64
        Accepted samples, and samples rejected (non-finite output: for stereo,
        outside the declared estimand ``d > d_min``).
    loo_mean : (N, G, m) or None
    loo_cov : (N, G, m, m) or None
        The estimates with each of ``G`` groups of blocks left out in turn, for
        jackknife standard errors of anything derived from the moments
        (:func:`jackknife_se`); None for a multi-point :func:`adaptive_moments`
        result, whose points have different numbers of groups.
    std_se : (N, m)
        Jackknife standard errors of the standard deviations ``sqrt(diag(cov))``.
    """

    mean: np.ndarray
    cov: np.ndarray
    mean_se: np.ndarray
    cov_se: np.ndarray
    n_used: np.ndarray
    n_rejected: np.ndarray
    loo_mean: np.ndarray | None
    loo_cov: np.ndarray | None
    std_se: np.ndarray

    @property
    def rejected_fraction(self) -> np.ndarray:
        return self.n_rejected / (self.n_used + self.n_rejected)

    @property
    def var_z_rel_se(self) -> np.ndarray:
        """Jackknife relative standard error of the depth (last output) variance, ``(N,)``."""
        return self.cov_se[:, -1, -1] / self.cov[:, -1, -1]

    def depth_variance_unstable(self, rel_se: float = DEFAULT_UNSTABLE_REL_SE) -> np.ndarray:
        """``(N,)`` True where :attr:`var_z_rel_se` exceeds ``rel_se``: heavy tails near d = 0 make
        the (truncated) depth variance dominated by rare samples, so moment metrics are unreliable."""
        return self.var_z_rel_se > rel_se


def _cov_from(n, M):
    if np.any(n < 2):
        i = int(np.argmax(n < 2))
        raise ValueError(f"point {i} has {int(n[i])} accepted samples; need at least 2 for a covariance")
    return M / (n - 1)[:, None, None]


def leave_one_out(groups: BlockStats) -> tuple[np.ndarray, np.ndarray]:
    """Moments with each group left out in turn.

    Returns
    -------
    mean : (N, G, m), cov : (N, G, m, m)
    """
    G = groups.blocks.size
    means, covs = [], []
    for g in range(G):
        n, _, mean, M = merge_blocks(groups.select(np.arange(G) != g))
        means.append(mean)
        covs.append(_cov_from(n, M))
    return np.stack(means, axis=1), np.stack(covs, axis=1)


def jackknife_se(values_loo: np.ndarray) -> np.ndarray:
    """Delete-a-group jackknife standard error from leave-one-out values ``(N, G, ...)`` -> ``(N, ...)``.

    Needs ``G >= 2``; with fewer groups raises ``ValueError``.
    """
    G = values_loo.shape[1]
    if G < 2:
        raise ValueError("a jackknife needs at least 2 groups of blocks (raise n_samples or lower block_size)")
    dev = values_loo - values_loo.mean(axis=1, keepdims=True)
    return np.sqrt((G - 1) / G * np.sum(dev * dev, axis=1))


def finalise(stats: BlockStats, n_groups: int = DEFAULT_GROUPS) -> MonteCarloMoments:
    """Turn per-block statistics (all blocks of a run) into :class:`MonteCarloMoments`."""
    if stats.blocks.size < 2 or n_groups < 2:
        raise ValueError(
            f"the jackknife needs at least 2 groups of blocks, got {stats.blocks.size} block(s) and "
            f"n_groups={n_groups} (raise n_samples or lower block_size)"
        )
    n, r, mean, M = merge_blocks(stats)
    cov = _cov_from(n, M)
    mean_loo, cov_loo = leave_one_out(group_blocks(stats, n_groups))
    return from_estimates(mean, cov, np.sqrt(np.diagonal(cov, axis1=1, axis2=2) / n[:, None]), n, r, mean_loo, cov_loo)


def from_estimates(mean, cov, mean_se, n_used, n_rejected, loo_mean, loo_cov) -> MonteCarloMoments:
    """:class:`MonteCarloMoments` from an estimator's moments and its leave-one-group-out estimates
    (covariance and standard-deviation standard errors by the jackknife)."""
    return MonteCarloMoments(
        mean=mean, cov=cov, mean_se=mean_se, cov_se=jackknife_se(loo_cov), n_used=n_used, n_rejected=n_rejected,
        loo_mean=loo_mean, loo_cov=loo_cov,
        std_se=jackknife_se(np.sqrt(np.clip(np.diagonal(loo_cov, axis1=2, axis2=3), 0, None))),
    )
