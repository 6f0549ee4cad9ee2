"""Block-seeded, exactly mergeable Monte Carlo moments of y = f(x), x ~ N(mu, Sigma).

Seeding scheme
--------------
The samples of point ``i`` are drawn in fixed-size blocks. Block ``k`` of point
``i`` uses its own generator ``PCG64(SeedSequence([*seed, i, k]))`` where
``seed`` is an int or a tuple of ints (the pipeline passes
``(root_seed, scenario_key)``) and ``i`` is the *global* index of the point in
its scene. Block ``k`` holds ``block_size`` samples except the last, which holds
the remainder of ``n_samples``. Which blocks are computed together (a shard,
a job, a chunk in memory) therefore never changes a sample.

Statistics
----------
Each block is reduced to ``(count, rejected, mean, M2)`` with ``M2`` the sum of
outer products of deviations from the block mean (two passes over a block held
in memory). Blocks are merged in increasing block order by the exact pairwise
update of Chan, Golub & LeVeque (1979), so a result depends only on
``(func, mean, cov, n_samples, block_size, seed)``. Samples whose output is not
finite (stereo: disparity <= 0) are rejected, counted, and never averaged.
Memory is bounded by one block, whatever ``n_samples`` is.

Uncertainty of everything derived from the moments is estimated by a
delete-a-group jackknife over ``G`` fixed groups of blocks (block ``k`` belongs
to group ``k mod G``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .checks import broadcast_mean_cov
from .cholesky import cholesky

__all__ = [
    "BlockStats",
    "MonteCarloMoments",
    "block_sizes",
    "block_generator",
    "draw_block",
    "input_factors",
    "block_statistics",
    "merge_blocks",
    "group_blocks",
    "finalise",
    "from_estimates",
    "leave_one_out",
    "jackknife_se",
    "moments",
    "shard_blocks",
    "concat_by_block",
    "DEFAULT_BLOCK_SIZE",
    "DEFAULT_GROUPS",
    "DEFAULT_UNSTABLE_REL_SE",
]

DEFAULT_BLOCK_SIZE = 65536
DEFAULT_GROUPS = 16
#: Default of :meth:`MonteCarloMoments.depth_variance_unstable` (config key metrics.unstable_rel_se).
DEFAULT_UNSTABLE_REL_SE = 0.1


def _seed_tuple(seed) -> tuple[int, ...]:
    if isinstance(seed, (int, np.integer)):
        seed = (int(seed),)
    seed = tuple(int(s) for s in seed)
    if any(s < 0 for s in seed):
        raise ValueError(f"seed entries must be non-negative integers, got {seed}")
    return seed


def block_sizes(n_samples: int, block_size: int) -> np.ndarray:
    """Sizes of the blocks that make up ``n_samples`` samples, shape ``(K,)``."""
    n_samples, block_size = int(n_samples), int(block_size)
    if n_samples < 1:
        raise ValueError(f"n_samples must be >= 1, got {n_samples}")
    if block_size < 2:
        raise ValueError(f"block_size must be >= 2, got {block_size}")
    K = -(-n_samples // block_size)
    sizes = np.full(K, block_size, dtype=np.int64)
    sizes[-1] = n_samples - (K - 1) * block_size
    return sizes


def block_generator(seed, point: int, block: int) -> np.random.Generator:
    """The generator of block ``block`` of point ``point`` (see module docstring)."""
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(_seed_tuple(seed) + (int(point), int(block)))))


def input_factors(cov: np.ndarray) -> np.ndarray:
    """Lower Cholesky factors ``(N, n, n)`` of input covariances ``(N, n, n)``: the ``L`` of
    ``x = mu + L z`` in every block drawer (plain, control-variate and diagnostics draws share it,
    so they draw the same samples)."""
    return np.moveaxis(cholesky(cov), -1, 0)


def draw_block(seed, point: int, block: int, size: int, mean_i, chol_i, out=None) -> np.ndarray:
    """Draw the ``size`` input samples of one block, returned as an ``(n, size)`` array.

    The block's standard normals fill an ``(n, size)`` array in C order and
    column ``s`` is sample ``s``: ``x_s = mu + L z_s`` with ``L`` the lower
    Cholesky factor. This sample-per-column layout keeps every later pass over
    the block contiguous in memory. ``out`` (a C-contiguous float64 array of at
    least ``n * size`` elements) is reused when given.
    """
    mean_i = np.asarray(mean_i, dtype=float)
    n = mean_i.size
    if out is None:
        out = np.empty(n * size)
    z = out.reshape(-1)[: n * size].reshape(n, size)
    block_generator(seed, point, block).standard_normal(out=z)
    if np.count_nonzero(chol_i - np.diag(np.diagonal(chol_i))) == 0:
        for a in range(n):  # row by row: the second pass finds the row still in cache
            row = z[a]
            row *= chol_i[a, a]
            row += mean_i[a]
    else:
        z[...] = chol_i @ z
        z += mean_i[:, None]
    return z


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


def block_statistics(func, mean, cov, n_samples: int, seed, block_size: int = DEFAULT_BLOCK_SIZE,
                     blocks=None, point_ids=None, progress=None) -> BlockStats:
    """Draw the given blocks of every point and reduce each to mergeable statistics.

    Parameters
    ----------
    func : callable, ``(B, n) -> (B, m)``
        Non-finite output rows are rejected.
    mean : array_like, shape (N, n)
    cov : array_like, shape (N, n, n) or (n, n)
    n_samples : int
        Samples per point in the whole run (fixes the block layout).
    seed : int or tuple of int
    block_size : int
    blocks : array_like of int, optional
        Which blocks to compute (default: all). A shard passes its share.
    point_ids : array_like of int, shape (N,), optional
        Global point indices used in the seed (default ``arange(N)``).
    progress : callable, optional
        Called as ``progress(points_done, samples_done)`` after each point.

    Returns
    -------
    BlockStats
        With ``K = len(blocks)``.
    """
    mu, S = broadcast_mean_cov(mean, cov)
    N, n = mu.shape
    sizes = block_sizes(n_samples, block_size)
    blocks = np.arange(sizes.size) if blocks is None else np.asarray(blocks, dtype=np.int64)
    if blocks.size and (blocks.min() < 0 or blocks.max() >= sizes.size):
        raise ValueError(f"blocks must lie in [0, {sizes.size}), got {blocks.min()}..{blocks.max()}")
    if np.any(np.diff(blocks) <= 0):
        raise ValueError("blocks must be strictly increasing")
    point_ids = np.arange(N) if point_ids is None else np.asarray(point_ids, dtype=np.int64)
    if point_ids.shape != (N,):
        raise ValueError(f"point_ids must have shape ({N},), got {point_ids.shape}")
    L = input_factors(S)
    seed = _seed_tuple(seed)
    K = blocks.size
    m = None
    buf = np.empty(n * (int(sizes[blocks].max()) if K else 0))
    done = 0
    for i in range(N):
        for j, k in enumerate(blocks):
            size = int(sizes[k])
            xT = draw_block(seed, point_ids[i], k, size, mu[i], L[i], out=buf)
            yT = np.asarray(func(xT.T)).T  # (m, size); contiguous for column-major outputs
            if not (yT.flags.c_contiguous and yT.flags.writeable):
                yT = np.ascontiguousarray(yT).copy() if not yT.flags.writeable else np.ascontiguousarray(yT)
            if m is None:
                m = yT.shape[0]
                count = np.zeros((N, K), np.int64)
                rejected = np.zeros((N, K), np.int64)
                bmean = np.zeros((N, K, m))
                bm2 = np.zeros((N, K, m, m))
            sums = yT.sum(axis=1)
            if not np.isfinite(sums).all():  # a finite sum means every sample is finite
                yT = np.ascontiguousarray(yT[:, np.isfinite(yT).all(axis=0)])
                sums = yT.sum(axis=1)
                if not np.isfinite(sums).all():
                    raise ValueError(f"the sum of finite func values overflows in block {k} of point "
                                     f"{point_ids[i]}: rescale func's output")
            c = yT.shape[1]
            count[i, j] = c
            rejected[i, j] = size - c
            if c:
                mu_b = sums / c
                for a in range(m):  # row by row, while the row is in cache
                    yT[a] -= mu_b[a]
                bmean[i, j] = mu_b
                for a in range(m):
                    for b in range(a, m):
                        bm2[i, j, a, b] = bm2[i, j, b, a] = np.dot(yT[a], yT[b])
            done += size
        if progress is not None:
            progress(i + 1, done)
    if m is None:  # no blocks requested: infer m from one evaluation
        m = np.asarray(func(mu[:1])).shape[1]
        count = np.zeros((N, 0), np.int64)
        rejected = np.zeros((N, 0), np.int64)
        bmean = np.zeros((N, 0, m))
        bm2 = np.zeros((N, 0, m, m))
    return BlockStats(blocks, count, rejected, bmean, bm2)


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


def moments(func, mean, cov, n_samples: int, seed, block_size: int = DEFAULT_BLOCK_SIZE,
            n_groups: int = DEFAULT_GROUPS, point_ids=None, progress=None) -> MonteCarloMoments:
    """Monte Carlo mean and covariance of ``func(x)``, ``x ~ N(mean, cov)``, per point.

    Parameters
    ----------
    func : callable, ``(B, n) -> (B, m)``
    mean : array_like, shape (N, n) or (n,)
    cov : array_like, shape (N, n, n) or (n, n)
    n_samples : int
        Samples per point (accepted + rejected).
    seed : int or tuple of int
    block_size : int
        Samples per seeded block; memory is O(block_size).
    n_groups : int
        Jackknife groups of blocks (at least 2 blocks are needed).

    Returns
    -------
    MonteCarloMoments
    """
    stats = block_statistics(func, mean, cov, n_samples, seed, block_size, point_ids=point_ids, progress=progress)
    return finalise(stats, n_groups)


def shard_blocks(n_samples: int, block_size: int, shards: int, shard: int) -> np.ndarray:
    """The blocks of shard ``shard`` of ``shards``: contiguous, near-equal ranges of block indices."""
    K = block_sizes(n_samples, block_size).size
    if not 0 <= shard < shards:
        raise ValueError(f"shard must be in [0, {shards}), got {shard}")
    if shards > K:
        raise ValueError(f"montecarlo.shards = {shards} exceeds the {K} blocks of samples / block_size")
    return np.array_split(np.arange(K), shards)[shard]
