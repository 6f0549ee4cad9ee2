"""Block-seeded, exactly mergeable Monte Carlo moments of y = f(x), x ~ N(mu, Sigma).

Seeding scheme
--------------
The samples of point ``i`` are drawn in fixed-size blocks. Block ``k`` of point
``i`` uses its own generator ``PCG64(SeedSequence([*seed, i, k]))`` where
``seed`` is an int or a tuple of ints (the pipeline passes
``(root_seed, scenario_key)``) and ``i`` is the *global* index of the point in
its scene. Block ``k`` holds ``block_size`` samples except the last, which holds
the remainder of ``n_samples``. A block is drawn in sub-blocks of
:data:`SUB_BLOCK` samples (the last holds the remainder of the block), one
after another from the block's generator; sub-block ``t``'s standard normals
fill an ``(n, size_t)`` array in C order, column ``s`` its sample ``s``. Which
blocks are computed together (a shard, a job, a chunk in memory) therefore
never changes a sample.

Statistics
----------
Each sub-block is reduced while it is in cache, ``M2`` from two passes over it
(sums, then centred cross products, both BLAS dot products), and a block's
sub-blocks are merged in order into mergeable statistics
:class:`~stereo_uq.blockstats.BlockStats` ``(count, rejected, mean, M2)``;
:mod:`stereo_uq.blockstats` merges blocks in block order and turns them into
moments with delete-a-group jackknife errors (its names are re-exported here).
Samples whose output is not finite (stereo: disparity <= 0, or ``d <= d_min``
under the declared estimand) are rejected, counted, and never averaged. The
memory for samples is one sub-block, whatever ``n_samples`` and ``block_size``
are; the statistics kept take ``O(m^2)`` per block.

Determinism: a result depends only on ``(func, mean, cov, n_samples,
block_size, seed)``. The sub-blocks' sums and cross products are BLAS calls,
whose last bits would depend on the BLAS thread count (OpenBLAS splits dot
products longer than 10000 across threads); :func:`block_statistics` runs
with one BLAS thread (:func:`stereo_uq.perf.one_blas_thread`), so results are
bit-identical whatever the environment sets, and whatever ``--cores`` or
shard count the pipeline runs with.
"""

from __future__ import annotations

import math

import numpy as np

from . import blockstats
from .blockstats import (DEFAULT_GROUPS, DEFAULT_UNSTABLE_REL_SE, BlockStats, MonteCarloMoments,  # noqa: F401
                         concat_by_block, finalise, from_estimates, group_blocks, jackknife_se, leave_one_out,
                         merge_along, merge_blocks)  # every name of blockstats.__all__, re-exported below
from .checks import broadcast_mean_cov
from .cholesky import cholesky
from .perf import one_blas_thread

__all__ = [
    "block_sizes",
    "block_generator",
    "draw_block",
    "input_factors",
    "block_statistics",
    "moments",
    "shard_blocks",
    "DEFAULT_BLOCK_SIZE",
    "SUB_BLOCK",
] + blockstats.__all__  # re-exported: the Monte Carlo API in one namespace

DEFAULT_BLOCK_SIZE = 65536
#: Samples drawn and reduced together (part of the seeding scheme, see above): a sub-block's inputs
#: and outputs, about 1.8 MB for a 4 -> 3 map, stay in a core's L2 cache through every pass over them.
SUB_BLOCK = 32768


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


def sub_block_sizes(size: int) -> list[int]:
    """Sizes of the sub-blocks a block of ``size`` samples is drawn in (see module docstring)."""
    return [min(SUB_BLOCK, size - a) for a in range(0, size, SUB_BLOCK)]


def draw_block(seed, point: int, block: int, size: int, mean_i, chol_i, out=None) -> np.ndarray:
    """Draw the ``size`` input samples of one block, returned as an ``(n, size)`` array.

    Column ``s`` is sample ``s``: ``x_s = mu + L z_s`` with ``L`` the lower
    Cholesky factor, the sub-blocks side by side in order (the module docstring
    gives the layout of the standard normals). This sample-per-column layout
    keeps every later pass over the block contiguous in memory. ``out`` (a
    C-contiguous float64 array of at least ``n * size`` elements) is reused
    when given.
    """
    rng = block_generator(seed, point, block)
    sizes = sub_block_sizes(size)
    diagonal = _diagonal_column(chol_i)
    if len(sizes) == 1:
        return _fill_sub_block(rng, size, mean_i, chol_i, out, diagonal)
    n = np.size(mean_i)
    x = (np.empty(n * size) if out is None else out).reshape(-1)[: n * size].reshape(n, size)
    buf = np.empty(n * SUB_BLOCK)
    a = 0
    for sz in sizes:
        x[:, a:a + sz] = _fill_sub_block(rng, sz, mean_i, chol_i, buf, diagonal)
        a += sz
    return x


def _diagonal_column(chol_i: np.ndarray):
    """``diag(chol_i)`` as an ``(n, 1)`` column if ``chol_i`` is diagonal (scaling then replaces the product), else None."""
    d = np.diagonal(chol_i)
    return d.reshape(-1, 1) if np.count_nonzero(chol_i - np.diag(d)) == 0 else None


def _fill_sub_block(rng: np.random.Generator, size: int, mean_i, chol_i, out=None, diagonal=None) -> np.ndarray:
    """The next ``size`` samples of ``rng``'s block as an ``(n, size)`` array (C order, in ``out`` if given).
    ``diagonal``: :func:`_diagonal_column` of ``chol_i``, computed once by the caller."""
    mean_i = np.asarray(mean_i, dtype=float).reshape(-1, 1)
    n = mean_i.shape[0]
    z = (np.empty(n * size) if out is None else out.reshape(-1)[: n * size]).reshape(n, size)
    rng.standard_normal(out=z)
    if diagonal is not None:
        z *= diagonal  # a sub-block stays in cache between the two passes
    else:
        z[...] = chol_i @ z
    z += mean_i
    return z


def _reduce_sub_block(yT: np.ndarray, ones: np.ndarray, mean_out: np.ndarray, m2_out: np.ndarray, where) -> int:
    """Reduce the finite columns of ``yT`` ``(m, s)`` to their count (returned), mean and ``M2`` (written
    to ``mean_out (m,)`` and ``m2_out (m, m)``, zero-filled, left as they are if no column is finite)
    in two passes over ``yT``, both BLAS (sums as one matrix-vector product with ones: 2-3x
    ``np.sum``'s speed; then dot products of the centred rows). ``yT`` is centred in place. Written
    with few numpy calls: at a sub-block's size their overhead is a tenth of the work. ``where``:
    ``(block, point)`` for the error message."""
    sums = yT @ ones[: yT.shape[1]]
    if not math.isfinite(sum(sums.tolist())):  # a finite sum of sums means every sample is finite
        yT = np.ascontiguousarray(yT[:, np.isfinite(yT).all(axis=0)])
        sums = yT @ ones[: yT.shape[1]]
        if not np.isfinite(sums).all():
            raise ValueError(f"the sum of finite func values overflows in block {where[0]} of point {where[1]}: "
                             "rescale func's output")
    m, c = yT.shape
    if c:
        np.divide(sums, c, out=mean_out)
        yT -= mean_out[:, None]
        rows = list(yT)
        for a in range(m):
            for b in range(a, m):
                m2_out[a, b] = m2_out[b, a] = np.dot(rows[a], rows[b])
    return c


#: Blocks handled together: their generators are built ahead (built between two blocks, a generator
#: costs 5x as much: the block's passes have evicted what seeding needs from cache), and their
#: sub-block statistics are merged in one vectorised step, in memory bounded by the batch.
BATCH = 64


@one_blas_thread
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
    diagonals = [_diagonal_column(Li) for Li in L]
    seed = _seed_tuple(seed)
    K = blocks.size
    largest = int(sizes[blocks].max()) if K else 0
    T = len(sub_block_sizes(largest))
    m = None
    width = min(SUB_BLOCK, largest)
    buf, ones = np.empty(n * width), np.ones(width)
    done = 0
    for i in range(N):
        for j0 in range(0, K, BATCH):
            batch = blocks[j0:j0 + BATCH]
            rngs = [block_generator(seed, point_ids[i], k) for k in batch]
            for jj, (k, rng) in enumerate(zip(batch, rngs)):
                for t, size in enumerate(sub_block_sizes(int(sizes[k]))):
                    xT = _fill_sub_block(rng, size, mu[i], L[i], buf, diagonals[i])
                    yT = np.asarray(func(xT.T)).T  # (m, size); contiguous for column-major outputs
                    if not (yT.flags.c_contiguous and yT.flags.writeable):
                        yT = np.ascontiguousarray(yT).copy() if not yT.flags.writeable else np.ascontiguousarray(yT)
                    if m is None:
                        m = yT.shape[0]
                        count, rejected = np.zeros((N, K), np.int64), np.zeros((N, K), np.int64)
                        bmean, bm2 = np.zeros((N, K, m)), np.zeros((N, K, m, m))
                        # sub-block statistics of one batch of blocks
                        scount, smean, sm2 = (np.zeros((BATCH, T), np.int64), np.zeros((BATCH, T, m)),
                                              np.zeros((BATCH, T, m, m)))
                    c = scount[jj, t] = _reduce_sub_block(yT, ones, smean[jj, t], sm2[jj, t], (k, point_ids[i]))
                    rejected[i, j0 + jj] += size - c
                    done += size
            nb = batch.size  # merge each block's sub-blocks in order (missing ones are zeros: no-ops)
            count[i, j0:j0 + nb], bmean[i, j0:j0 + nb], bm2[i, j0:j0 + nb] = blockstats.merge_along(
                scount[:nb], smean[:nb], sm2[:nb])
            scount[...], smean[...], sm2[...] = 0, 0.0, 0.0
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
