import tracemalloc

import numpy as np
import pytest
from scipy import stats

from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.groundtruth import montecarlo as mc


def _documented_block(seed, point, block, size, mu, L):
    """A block's samples built from the module docstring alone (independent of the library):
    PCG64(SeedSequence([*seed, point, block])), sub-blocks of SUB_BLOCK filled (n, s) in C order."""
    seed = (seed,) if isinstance(seed, int) else tuple(seed)
    g = np.random.Generator(np.random.PCG64(np.random.SeedSequence([*seed, point, block])))
    sizes = [min(mc.SUB_BLOCK, size - a) for a in range(0, size, mc.SUB_BLOCK)]
    z = np.concatenate([g.standard_normal((len(mu), s)) for s in sizes], axis=1)
    return np.asarray(mu, dtype=float)[:, None] + L @ z


def _point(stereo, d_over_sd, sigma=0.5, X=1.0, Y=-0.5):
    sd = sigma * np.sqrt(2)
    Z = stereo.focal_px * stereo.baseline_m / (d_over_sd * sd)
    return stereo.project(np.array([[X, Y, Z]])), pixel_covariance(np.array([sigma])), Z


def test_agrees_with_plain_independent_monte_carlo(stereo):
    mu, S, _ = _point(stereo, 30)
    res = mc.moments(stereo.triangulate, mu, S, 2**20, seed=3, block_size=2**16)
    x = np.random.default_rng(99).multivariate_normal(mu[0], S[0], size=2**20)
    y = stereo.triangulate(x)
    y = y[np.isfinite(y).all(1)]
    m_ref, C_ref = y.mean(0), np.cov(y.T)
    z = (res.mean[0] - m_ref) / (res.mean_se[0] * np.sqrt(2))
    assert np.all(np.abs(z) < 4.5), z
    # variances: two independent estimates, each with relative s.e. ~ sqrt(2/n) for near-Gaussian y
    rel = np.diag(res.cov[0]) / np.diag(C_ref) - 1
    assert np.all(np.abs(rel) < 4.5 * np.sqrt(2 / 2**20) * np.sqrt(2)), rel
    # the jackknife s.e. of the variances is close to the Gaussian-theory value
    ratio = np.diag(res.cov_se[0]) / (np.diag(res.cov[0]) * np.sqrt(2 / 2**20))
    assert np.all((ratio > 0.5) & (ratio < 2.0)), ratio


def test_rejected_fraction_matches_gaussian_disparity(stereo):
    mu, S, _ = _point(stereo, 2.0)
    n = 2**19
    res = mc.moments(stereo.triangulate, mu, S, n, seed=5, block_size=2**15)
    p = stats.norm.cdf(-2.0)
    assert res.n_used[0] + res.n_rejected[0] == n
    assert abs(res.rejected_fraction[0] - p) < 4.5 * np.sqrt(p * (1 - p) / n)


def test_depth_bias_matches_sibley(stereo):
    """E[Z] - Z = Z sigma_d^2 / d^2 to second order (Sibley et al. 2005); at d / sigma_d = 20 the
    next term (3 Z sigma_d^4 / d^4) is below one standard error."""
    mu, S, Z = _point(stereo, 20.0)
    res = mc.moments(stereo.triangulate, mu, S, 2**22, seed=11, block_size=2**16)
    bias = res.mean[0, 2] - Z
    expected = Z / 20.0**2
    assert abs(bias - expected) < 4 * res.mean_se[0, 2], (bias, expected, res.mean_se[0, 2])
    assert bias > 20 * res.mean_se[0, 2]  # and the bias is resolved, not noise


def test_merge_equals_direct_two_pass(stereo):
    mu, S, _ = _point(stereo, 15)
    n, bs = 10_000, 1024
    res = mc.moments(stereo.triangulate, mu, S, n, seed=(7, 8), block_size=bs, n_groups=4)
    sizes = mc.block_sizes(n, bs)
    L = np.linalg.cholesky(S[0])
    x = np.concatenate([_documented_block((7, 8), 0, k, int(s), mu[0], L).T for k, s in enumerate(sizes)])
    assert x.shape == (n, 4)
    y = stereo.triangulate(x)
    np.testing.assert_allclose(res.mean[0], y.mean(0), rtol=1e-13)
    np.testing.assert_allclose(res.cov[0], np.cov(y.T), rtol=1e-10)


def test_sub_blocks_are_drawn_in_order_from_the_block_generator(stereo):
    """A block longer than SUB_BLOCK is its sub-blocks side by side, each an (n, size) C-order fill
    of the block's own PCG64 stream (the documented layout), for a diagonal and a full factor."""
    mu = stereo.project(np.array([[1.0, -0.5, 20.0]]))[0]
    size = 2 * mc.SUB_BLOCK + 1000
    A = np.random.default_rng(4).normal(size=(4, 4))
    for L in (np.diag([0.5, 0.4, 0.6, 0.3]), np.linalg.cholesky(A @ A.T + np.eye(4))):
        cov = L @ L.T
        plan = mc.iter_blocks(np.stack([mu, mu]), np.stack([cov, cov]), 4 * size, (3, 9), size,
                              blocks=[2], point_ids=[4, 5])
        blk = list(plan)[1]
        assert (blk.i, blk.j, blk.k, blk.point_id, blk.size) == (1, 0, 2, 5, size)
        x = blk.samples()
        g = np.random.Generator(np.random.PCG64(np.random.SeedSequence([3, 9, 5, 2])))
        z = np.concatenate([g.standard_normal((4, s)) for s in (mc.SUB_BLOCK, mc.SUB_BLOCK, 1000)], axis=1)
        np.testing.assert_allclose(x, mu[:, None] + plan.chol[1] @ z, rtol=0, atol=1e-12)
        np.testing.assert_allclose(plan.chol[1], L, rtol=0, atol=1e-12)
        assert x.shape == (4, size)


def test_statistics_of_sub_blocked_blocks_equal_direct_two_pass(stereo):
    """Blocks of 2 full sub-blocks and a partial one, with rejected samples (d / sigma_d = 2.5):
    each block's count, rejected, mean and M2 equal a two-pass reduction of its accepted samples."""
    mu, S, _ = _point(stereo, 2.5)
    bs = 2 * mc.SUB_BLOCK + 4464
    n = 2 * bs + 5000  # and a last block shorter than one sub-block
    st = mc.block_statistics(stereo.triangulate, mu, S, n, seed=6, block_size=bs)
    L = np.linalg.cholesky(S[0])
    for k, size in enumerate(mc.block_sizes(n, bs)):
        y = stereo.triangulate(_documented_block(6, 0, k, int(size), mu[0], L).T)
        y = y[np.isfinite(y).all(axis=1)]
        d = y - y.mean(axis=0)
        assert st.count[0, k] == len(y) and st.rejected[0, k] == size - len(y) > 0
        np.testing.assert_allclose(st.mean[0, k], y.mean(axis=0), rtol=1e-13)
        np.testing.assert_allclose(st.m2[0, k], d.T @ d, rtol=1e-11)


def test_drawers_run_with_one_blas_thread_and_do_not_depend_on_the_thread_count(stereo):
    from threadpoolctl import threadpool_info, threadpool_limits

    def blas_threads():
        return [i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"]

    seen = []

    def func(x):
        seen.append(blas_threads())
        return stereo.triangulate(x)

    mu, S, _ = _point(stereo, 12)
    before = blas_threads()
    results = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            results.append(mc.moments(func, mu, S, 4 * mc.SUB_BLOCK, seed=2, block_size=mc.SUB_BLOCK))
    assert seen and all(t and set(t) == {1} for t in seen)
    assert blas_threads() == before  # the limit is restored afterwards
    assert np.array_equal(results[0].cov, results[1].cov) and np.array_equal(results[0].mean, results[1].mean)


def test_blocks_grouped_any_way_give_identical_results(stereo, rng):
    mu = stereo.project(np.array([[0.0, 0.0, 10.0], [2.0, 1.0, 60.0], [-1.0, 0.0, 150.0]]))
    S = pixel_covariance(np.array([0.5, 1.0, 0.7]))
    kw = dict(n_samples=50_000, seed=(1, 2), block_size=4096)
    whole = mc.block_statistics(stereo.triangulate, mu, S, **kw)
    K = whole.blocks.size
    for n_shards in (2, 3, 4):
        parts = [mc.block_statistics(stereo.triangulate, mu, S, blocks=b, **kw)
                 for b in np.array_split(np.arange(K), n_shards)]
        cat = mc.BlockStats.concat(parts[::-1])
        for name in ("count", "rejected", "mean", "m2"):
            assert np.array_equal(getattr(cat, name), getattr(whole, name))
    # points computed in separate calls (with their global ids) are the same samples
    single = mc.block_statistics(stereo.triangulate, mu[1:2], S[1:2], point_ids=[1], **kw)
    assert np.array_equal(single.m2[0], whole.m2[1])
    a, b = mc.finalise(whole), mc.finalise(mc.BlockStats.concat(parts))
    assert np.array_equal(a.cov, b.cov) and np.array_equal(a.cov_se, b.cov_se)


def test_groups_and_leave_one_out_equal_direct_statistics_and_one_by_one_merges(rng):
    """The vectorised grouping and leave-one-group-out folds: equal to two-pass statistics of the
    pooled raw samples, and bit for bit to merging the same blocks one by one with merge_blocks."""
    N, K, G, m = 2, 23, 5, 2
    sizes = rng.integers(2, 40, size=(N, K))
    sizes[1, 7] = 0  # an empty block (every sample rejected)
    samples = [[rng.normal(3.0, 2.0, size=(sizes[i, k], m)) for k in range(K)] for i in range(N)]
    mean = np.array([[x.mean(0) if len(x) else np.zeros(m) for x in row] for row in samples])
    m2 = np.array([[(x - x.mean(0)).T @ (x - x.mean(0)) if len(x) else np.zeros((m, m)) for x in row]
                   for row in samples])
    blocks = np.arange(K) * 3 + 1  # a shard's blocks need not start at 0 or be contiguous
    stats = mc.BlockStats(blocks, sizes, rng.integers(0, 5, size=(N, K)), mean, m2)
    groups = mc.group_blocks(stats, G)
    loo_mean, loo_cov = mc.leave_one_out(groups)
    for g in range(G):
        sel = blocks % G == g
        n, r, mu, M = mc.merge_blocks(stats.select(sel))
        assert np.array_equal(groups.count[:, g], n) and np.array_equal(groups.rejected[:, g], r)
        assert np.array_equal(groups.mean[:, g], mu) and np.array_equal(groups.m2[:, g], M)
        n, _, mu, M = mc.merge_blocks(groups.select(np.arange(G) != g))
        assert np.array_equal(loo_mean[:, g], mu) and np.array_equal(loo_cov[:, g], M / (n - 1)[:, None, None])
        for i in range(N):
            pooled = np.concatenate([samples[i][k] for k in np.flatnonzero(sel)])
            np.testing.assert_allclose(groups.mean[i, g], pooled.mean(0), rtol=1e-12)
            np.testing.assert_allclose(groups.m2[i, g], (pooled - pooled.mean(0)).T @ (pooled - pooled.mean(0)),
                                       rtol=1e-12)
            rest = np.concatenate([samples[i][k] for k in np.flatnonzero(~sel)])
            np.testing.assert_allclose(loo_cov[i, g], np.cov(rest.T), rtol=1e-12)
    # a part with count 0 and zero statistics changes a merge not at all, bit for bit
    pad = lambda a: np.concatenate([a, np.zeros_like(a[:, :1])], axis=1)
    merged = mc.merge_along(stats.count, stats.mean, stats.m2)
    padded = mc.merge_along(pad(stats.count), pad(stats.mean), pad(stats.m2))
    assert all(np.array_equal(a, b) for a, b in zip(merged, padded))


def test_seed_determinism(stereo):
    mu, S, _ = _point(stereo, 10)
    r1 = mc.moments(stereo.triangulate, mu, S, 20_000, seed=1, block_size=2048)
    r2 = mc.moments(stereo.triangulate, mu, S, 20_000, seed=1, block_size=2048)
    r3 = mc.moments(stereo.triangulate, mu, S, 20_000, seed=2, block_size=2048)
    assert np.array_equal(r1.mean, r2.mean) and np.array_equal(r1.cov, r2.cov)
    assert not np.array_equal(r1.mean, r3.mean)


def test_memory_is_bounded_by_block_size(stereo):
    mu, S, _ = _point(stereo, 10)

    def peak(n):
        tracemalloc.start()
        mc.moments(stereo.triangulate, mu, S, n, seed=1, block_size=2**14)
        p = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        return p

    small, large = peak(2**17), peak(2**21)
    assert large <= 1.2 * small, (small, large)


def test_shapes_and_errors(stereo):
    mu = stereo.project(np.array([[0.0, 0.0, 10.0], [1.0, 0.0, 20.0]]))
    res = mc.moments(stereo.triangulate, mu, np.eye(4) * 0.25, 8192, seed=0, block_size=1024)
    assert res.mean.shape == (2, 3) and res.cov.shape == (2, 3, 3) and res.mean_se.shape == (2, 3)
    assert res.n_used.shape == res.n_rejected.shape == (2,)
    with pytest.raises(ValueError, match="positive definite"):
        mc.moments(stereo.triangulate, mu, -np.eye(4), 1000, seed=0)
    with pytest.raises(ValueError, match="n_samples"):
        mc.moments(stereo.triangulate, mu, np.eye(4), 0, seed=0)
    with pytest.raises(ValueError, match="at least 2 groups"):
        mc.moments(stereo.triangulate, mu, np.eye(4), 1000, seed=0, block_size=2048)
    with pytest.raises(ValueError, match="seed"):
        mc.moments(stereo.triangulate, mu, np.eye(4), 1000, seed=-1, block_size=100)
    # finite values whose block sum overflows: an error, not an infinite mean
    with pytest.raises(ValueError, match="overflows in block 0 of point 0"), np.errstate(over="ignore"):
        mc.moments(lambda x: np.full(x.shape[:-1] + (1,), 1e306), mu, np.eye(4), 1000, seed=0, block_size=500)


