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
Each block is reduced to mergeable statistics :class:`~stereo_uq.blockstats.BlockStats`
``(count, rejected, mean, M2)``, ``M2`` from two passes over the block held in
memory; :mod:`stereo_uq.blockstats` merges blocks in block order and turns them
into moments with delete-a-group jackknife errors (its names are re-exported
here). Samples whose output is not finite (stereo: disparity <= 0, or
``d <= d_min`` under the declared estimand) are rejected, counted, and never
averaged. Memory is bounded by one block, whatever ``n_samples`` is.

Determinism: a result depends only on ``(func, mean, cov, n_samples,
block_size, seed)`` and the BLAS thread count. The block's cross products are
BLAS dot products, which OpenBLAS splits across threads for vectors longer than
10000, so with another thread count the last bits can differ (measured:
up to 2e-16 relative). Pipeline jobs always run with one BLAS thread (Snakemake sets
``OPENBLAS_NUM_THREADS`` to a rule's ``threads``, 1 for every rule here), so
the pipeline's tables are bit-identical whatever ``--cores`` or shard count.
"""

from __future__ import annotations

import numpy as np

from . import blockstats
from .blockstats import (DEFAULT_GROUPS, DEFAULT_UNSTABLE_REL_SE, BlockStats, MonteCarloMoments,  # noqa: F401
                         concat_by_block, finalise, from_estimates, group_blocks, jackknife_se, leave_one_out,
                         merge_blocks)  # every name of blockstats.__all__, re-exported below
from .checks import broadcast_mean_cov
from .cholesky import cholesky

__all__ = [
    "block_sizes",
    "block_generator",
    "draw_block",
    "input_factors",
    "block_statistics",
    "moments",
    "shard_blocks",
    "DEFAULT_BLOCK_SIZE",
] + blockstats.__all__  # re-exported: the Monte Carlo API in one namespace

DEFAULT_BLOCK_SIZE = 65536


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
