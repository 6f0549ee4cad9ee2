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
from dataclasses import dataclass

import numpy as np

from . import blockstats
from .blockstats import (DEFAULT_GROUPS, DEFAULT_UNSTABLE_REL_SE, BlockStats, MonteCarloMoments,  # noqa: F401
                         concat_by_block, finalise, from_estimates, group_blocks, jackknife_groups, jackknife_se,
                         leave_one_group_out, leave_one_out,
                         merge_along, merge_blocks)  # every name of blockstats.__all__, re-exported below
from .checks import broadcast_mean_cov
from .cholesky import cholesky
from .perf import one_blas_thread

__all__ = [
    "block_sizes",
    "block_generator",
    "iter_blocks",
    "Block",
    "BlockPlan",
    "seed_tuple",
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


def seed_tuple(seed) -> tuple[int, ...]:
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
    return np.random.Generator(np.random.PCG64(np.random.SeedSequence(seed_tuple(seed) + (int(point), int(block)))))


def input_factors(cov: np.ndarray) -> np.ndarray:
    """Lower Cholesky factors ``(N, n, n)`` of input covariances ``(N, n, n)``: the ``L`` of
    ``x = mu + L z`` of every block (:func:`iter_blocks`)."""
    return np.moveaxis(cholesky(cov), -1, 0)


def sub_block_sizes(size: int) -> list[int]:
    """Sizes of the sub-blocks a block of ``size`` samples is drawn in (see module docstring)."""
    return [min(SUB_BLOCK, size - a) for a in range(0, size, SUB_BLOCK)]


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


@dataclass
class Block:
    """One seeded block of one point, as :func:`iter_blocks` yields it.

    Its samples come from its own generator ``rng`` and are drawn either as the
    plain estimator draws them (:meth:`sub_blocks`, :meth:`samples`) or as
    antithetic pairs (:meth:`antithetic`); a block is drawn once, one way.

    Attributes
    ----------
    i : int
        Row of the point in the ``mean`` / ``cov`` passed to :func:`iter_blocks`.
    j : int
        Position of the block among the requested blocks.
    k : int
        The block's index in the run (part of its seed).
    point_id : int
        The point's global index (part of its seed).
    size : int
        Samples in the block.
    rng : numpy.random.Generator
    mean : ndarray, shape (n,)
    chol : ndarray, shape (n, n)
        Lower Cholesky factor of the point's input covariance.
    first_of_point, last_of_point, last_of_batch : bool
        Where the block stands in the iteration (:data:`BATCH` blocks of a point share a batch).
    """

    i: int
    j: int
    k: int
    point_id: int
    size: int
    rng: np.random.Generator
    mean: np.ndarray
    chol: np.ndarray
    diagonal: np.ndarray | None
    first_of_point: bool
    last_of_point: bool
    last_of_batch: bool

    def sub_blocks(self, buf=None):
        """Yield the block's samples sub-block by sub-block, each an ``(n, s)`` array (in ``buf`` when
        given: each yielded array is overwritten by the next)."""
        for size in sub_block_sizes(self.size):
            yield _fill_sub_block(self.rng, size, self.mean, self.chol, buf, self.diagonal)

    def samples(self, out=None) -> np.ndarray:
        """All ``(n, size)`` samples of the block, its sub-blocks side by side (``out``: a C-contiguous
        float64 buffer of at least ``n * size`` elements, reused when given)."""
        sizes = sub_block_sizes(self.size)
        if len(sizes) == 1:
            return _fill_sub_block(self.rng, self.size, self.mean, self.chol, out, self.diagonal)
        n = self.mean.size
        x = (np.empty(n * self.size) if out is None else out).reshape(-1)[: n * self.size].reshape(n, self.size)
        buf = np.empty(n * SUB_BLOCK)
        a = 0
        for xs in self.sub_blocks(buf):
            x[:, a:a + xs.shape[1]] = xs
            a += xs.shape[1]
        return x

    def antithetic(self) -> np.ndarray:
        """The ``(n, size)`` samples as antithetic pairs: columns ``mu + L z`` then ``mu - L z``,
        ``z`` the block generator's first ``ceil(size / 2)`` standard normal vectors."""
        h = -(-self.size // 2)
        z = self.rng.standard_normal((self.mean.size, h))
        dz = self.chol @ z
        return np.concatenate([self.mean[:, None] + dz, self.mean[:, None] - dz], axis=1)[:, :self.size]


def iter_blocks(mean, cov, n_samples: int, seed, block_size: int = DEFAULT_BLOCK_SIZE, blocks=None,
                point_ids=None):
    """The seeded block loop: every requested block of every point, point by point, in block order.

    This is the one place that turns ``(mean, cov, n_samples, seed, block_size)`` into samples:
    the plain and control-variate estimators, the sample diagnostics and the figures all draw
    through it, so that they draw the run's samples (module docstring). Everything is checked
    before the first block is drawn.

    Parameters
    ----------
    mean : array_like, shape (N, n) or (n,)
    cov : array_like, shape (N, n, n) or (n, n)
        Input covariances (validated and factored once, :func:`input_factors`).
    n_samples : int
        Samples per point in the whole run (fixes the block layout, :func:`block_sizes`).
    seed : int or tuple of int
    block_size : int
    blocks : array_like of int, optional
        Which blocks to draw, strictly increasing in ``[0, K)`` (default: all).
    point_ids : array_like of int, shape (N,), optional
        Global point indices used in the seed (default ``arange(N)``).

    Returns
    -------
    BlockPlan
        Iterable over :class:`Block`; ``mean``, ``cov``, ``chol``, ``sizes``, ``blocks``, ``point_ids``
        and ``seed`` of the validated plan as attributes.
    """
    return BlockPlan(mean, cov, n_samples, seed, block_size, blocks, point_ids)


class BlockPlan:
    """The validated inputs of :func:`iter_blocks`; iterating yields its :class:`Block` objects."""

    def __init__(self, mean, cov, n_samples, seed, block_size, blocks=None, point_ids=None):
        self.mean, self.cov = broadcast_mean_cov(mean, cov)
        N = self.mean.shape[0]
        self.sizes = block_sizes(n_samples, block_size)
        K = self.sizes.size
        self.blocks = np.arange(K) if blocks is None else np.asarray(blocks, dtype=np.int64).reshape(-1)
        if self.blocks.size and (self.blocks.min() < 0 or self.blocks.max() >= K):
            raise ValueError(f"blocks must lie in [0, {K}), got {self.blocks.min()}..{self.blocks.max()}")
        if np.any(np.diff(self.blocks) <= 0):
            raise ValueError("blocks must be strictly increasing")
        self.point_ids = np.arange(N) if point_ids is None else np.asarray(point_ids, dtype=np.int64)
        if self.point_ids.shape != (N,):
            raise ValueError(f"point_ids must have shape ({N},), got {self.point_ids.shape}")
        self.seed = seed_tuple(seed)
        self.chol = input_factors(self.cov)
        self._diagonals = [_diagonal_column(Li) for Li in self.chol]

    @property
    def largest(self) -> int:
        """Samples in the largest requested block (0 if none)."""
        return int(self.sizes[self.blocks].max()) if self.blocks.size else 0

    def __len__(self) -> int:
        return self.mean.shape[0] * self.blocks.size

    def __iter__(self):
        K = self.blocks.size
        for i in range(self.mean.shape[0]):
            pid = int(self.point_ids[i])
            for j0 in range(0, K, BATCH):  # generators built ahead (see BATCH)
                batch = self.blocks[j0:j0 + BATCH]
                rngs = [block_generator(self.seed, pid, k) for k in batch]
                for jj, (k, rng) in enumerate(zip(batch, rngs)):
                    j = j0 + jj
                    yield Block(i, j, int(k), pid, int(self.sizes[k]), rng, self.mean[i], self.chol[i],
                                self._diagonals[i], j == 0, j == K - 1, jj == batch.size - 1)


@one_blas_thread
def block_statistics(func, mean, cov, n_samples: int, seed, block_size: int = DEFAULT_BLOCK_SIZE,
                     blocks=None, point_ids=None, progress=None) -> BlockStats:
    """Draw the given blocks of every point and reduce each to mergeable statistics.

    Parameters
    ----------
    func : callable, ``(B, n) -> (B, m)``
        Non-finite output rows are rejected.
    mean, cov, n_samples, seed, block_size, blocks, point_ids :
        As :func:`iter_blocks`.
    progress : callable, optional
        Called as ``progress(points_done, samples_done)`` after each point.

    Returns
    -------
    BlockStats
        With ``K = len(blocks)``.
    """
    plan = iter_blocks(mean, cov, n_samples, seed, block_size, blocks, point_ids)
    N, n = plan.mean.shape
    K = plan.blocks.size
    T = len(sub_block_sizes(plan.largest))
    m = None
    width = min(SUB_BLOCK, plan.largest)
    buf, ones = np.empty(n * width), np.ones(width)
    done = 0
    for blk in plan:
        i, jj = blk.i, blk.j % BATCH
        for t, xT in enumerate(blk.sub_blocks(buf)):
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
            c = scount[jj, t] = _reduce_sub_block(yT, ones, smean[jj, t], sm2[jj, t], (blk.k, blk.point_id))
            rejected[i, blk.j] += xT.shape[1] - c
            done += xT.shape[1]
        if blk.last_of_batch:  # merge each block's sub-blocks in order (missing ones are zeros: no-ops)
            j0, nb = blk.j - jj, jj + 1
            count[i, j0:j0 + nb], bmean[i, j0:j0 + nb], bm2[i, j0:j0 + nb] = blockstats.merge_along(
                scount[:nb], smean[:nb], sm2[:nb])
            scount[...], smean[...], sm2[...] = 0, 0.0, 0.0
        if blk.last_of_point and progress is not None:
            progress(i + 1, done)
    if m is None:  # no blocks requested: infer m from one evaluation
        m = np.asarray(func(plan.mean[:1])).shape[1]
        count = np.zeros((N, 0), np.int64)
        rejected = np.zeros((N, 0), np.int64)
        bmean = np.zeros((N, 0, m))
        bm2 = np.zeros((N, 0, m, m))
    return BlockStats(plan.blocks, count, rejected, bmean, bm2)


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
