"""Variance-reduced Monte Carlo moments: antithetic pairs and a second-order Taylor control variate.

Estimator (``montecarlo.estimator: control_variate``)
-----------------------------------------------------
Let ``q(x) = f(mu) + J d + 1/2 d^T H d`` (``d = x - mu``) be the second-order
Taylor polynomial of ``f`` about the mean. Its mean and covariance under
``x ~ N(mu, S)`` are known in closed form: they are exactly what
:func:`stereo_uq.propagation.propagators.second_order` computes. On the declared estimand
``A = {d_px > d_min}`` (:mod:`stereo_uq.geometry.estimand`), with ``c = f(mu)``,
``f~ = f - c``, ``q~ = q - c`` and ``P = P(A)`` in closed form,

    E[f~ | A]      = (E[q~]      + E[u])  / P,   u  = (f~ - q~) 1_A - q~ 1_not A
    E[f~ f~^T | A] = (E[q~ q~^T] + E[U])  / P,   U  = (f~ f~^T - q~ q~^T) 1_A - q~ q~^T 1_not A

and ``Cov[f | A] = E[f~ f~^T | A] - E[f~ | A] E[f~ | A]^T``. ``u`` and ``U`` are
averaged over *all* drawn samples, so both estimates are unbiased (the
covariance up to the ``O(1/n)`` term of the plug-in mean, far below its
standard error). Where ``f`` is close to ``q`` (large ``d / sigma_d``) ``u`` and
``U`` are small and the variance falls by orders of magnitude; near the trust
boundary the heavy tail makes ``f - q`` large and the gain vanishes.

Samples come in antithetic pairs ``(mu + L z, mu - L z)``: block ``k`` of point ``i``
draws ``ceil(size / 2)`` standard normals from the same seeded generator as the
plain estimator (:func:`stereo_uq.groundtruth.montecarlo.block_generator`). Pairs never
straddle a block, so blocks stay independent: everything is a per-block average,
merged exactly in block order, and the standard errors are delete-a-group
jackknife estimates (the i.i.d. formula does not hold for antithetic pairs).

From the same samples the plain estimator is computed too; per point the
pipeline keeps the control-variate estimate unless its jackknife variance of
the depth variance is larger than the plain one's (:func:`choose`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereo_uq.core.perf import one_blas_thread
from stereo_uq.groundtruth import montecarlo as mc

__all__ = ["CVStats", "cv_block_statistics", "taylor_moments", "finalise_cv", "choose",
           "ESTIMATORS"]

ESTIMATORS = ("plain", "control_variate")
_CHUNK = 8192


@dataclass
class CVStats:
    """Per-point, per-block averages over *all* drawn samples of the control-variate terms.

    Attributes
    ----------
    blocks : (K,) int64
    drawn : (N, K) int64
    u : (N, K, m)
    u2 : (N, K, m, m)
    """

    blocks: np.ndarray
    drawn: np.ndarray
    u: np.ndarray
    u2: np.ndarray

    @staticmethod
    def concat(parts: list[CVStats]) -> CVStats:
        """Concatenate along the block axis, sorted by block; duplicate blocks are an error."""
        return CVStats(*mc.concat_by_block(parts, ("drawn", "u", "u2")))


@one_blas_thread
def cv_block_statistics(func, jac0, hess0, mean, cov, n_samples: int, seed, block_size: int, blocks=None,
                        point_ids=None, progress=None) -> tuple[mc.BlockStats, CVStats]:
    """Draw the given antithetic blocks of every point; reduce each to plain and control-variate statistics.

    Parameters
    ----------
    func : callable, ``(B, n) -> (B, m)``
        The conditioned function (non-finite rows are outside the estimand).
    jac0 : (N, m, n)
        Jacobian of ``func`` at the means.
    hess0 : (N, m, n, n)
        Hessians of ``func`` at the means.
    mean, cov, n_samples, seed, block_size, blocks, point_ids, progress :
        As :func:`stereo_uq.groundtruth.montecarlo.block_statistics`.

    Returns
    -------
    plain : BlockStats
        Of the accepted samples (exactly as the plain estimator reduces a block).
    cv : CVStats
    """
    plan = mc.iter_blocks(mean, cov, n_samples, seed, block_size, blocks, point_ids)
    mu = plan.mean
    N, n = mu.shape
    f0 = np.asarray(func(mu), dtype=float)
    if not np.isfinite(f0).all():
        raise ValueError("the control variate needs func to be defined at every mean")
    m, K = f0.shape[1], plan.blocks.size
    count, rejected = np.zeros((N, K), np.int64), np.zeros((N, K), np.int64)
    bmean, bm2 = np.zeros((N, K, m)), np.zeros((N, K, m, m))
    u_out, u2_out = np.zeros((N, K, m)), np.zeros((N, K, m, m))
    pa, pb = np.triu_indices(n)  # the n (n + 1) / 2 products d_a d_b of the quadratic term
    done = 0
    for blk in plan:
        i, j, size = blk.i, blk.j, blk.size
        if blk.first_of_point:
            # q~ = [J | H'] [d; d_a d_b] with H'[k, (a, b)] = H[k, a, b] (a = b) or 2 H[k, a, b] / 2 (a < b)
            Hq = np.asarray(hess0[i], dtype=float)[:, pa, pb] * np.where(pa == pb, 0.5, 1.0)
            A = np.concatenate([np.asarray(jac0[i], dtype=float), Hq], axis=1)
        xT = blk.antithetic()
        su, sU = np.zeros(m), np.zeros((m, m))
        sf, sF, c = np.zeros(m), np.zeros((m, m)), 0
        for a in range(0, size, _CHUNK):  # cache-sized pieces; fixed within the block, so deterministic
            x = xT[:, a:a + _CHUNK]
            fT = np.asarray(func(x.T), dtype=float).T - f0[i][:, None]  # f~ (m, s)
            d = x - mu[i][:, None]
            qT = A @ np.concatenate([d, d[pa] * d[pb]])  # q~ (m, s)
            rT = fT - qT  # u on A
            if np.isfinite(fT.sum()):  # every sample in the estimand: the fast path
                fa = fT
                U = qT @ rT.T
                U += U.T + rT @ rT.T
            else:
                ok = np.isfinite(fT).all(axis=0)
                rT[:, ~ok] = -qT[:, ~ok]  # u = -q~ outside A
                qa, ra, qn = qT[:, ok], rT[:, ok], qT[:, ~ok]
                U = qa @ ra.T
                U += U.T + ra @ ra.T - qn @ qn.T
                fa = fT[:, ok]
            su += rT.sum(axis=1)
            sU += U
            c += fa.shape[1]
            sf += fa.sum(axis=1)
            sF += fa @ fa.T  # about f(mu): f~ is centred near 0, so the raw second moment keeps its digits
        count[i, j], rejected[i, j] = c, size - c
        u_out[i, j] = su / size
        u2_out[i, j] = sU / size
        if c:
            mb = sf / c
            bmean[i, j] = mb + f0[i]
            bm2[i, j] = sF - c * np.outer(mb, mb)
        done += size
        if blk.last_of_point and progress is not None:
            progress(i + 1, done)
    u2_out = 0.5 * (u2_out + np.swapaxes(u2_out, -1, -2))
    drawn = count + rejected
    return (mc.BlockStats(plan.blocks, count, rejected, bmean, bm2), CVStats(plan.blocks, drawn, u_out, u2_out))


def taylor_moments(mean_q, cov_q, centre) -> tuple[np.ndarray, np.ndarray]:
    """``E[q~]`` and ``E[q~ q~^T]`` of ``q~ = q - centre`` from the mean and covariance of ``q``."""
    e = np.asarray(mean_q, dtype=float) - np.asarray(centre, dtype=float)
    return e, np.asarray(cov_q, dtype=float) + e[:, :, None] * e[:, None, :]


def _estimate(drawn, u, u2, eq, eqq, centre, p_kept):
    """Control-variate mean and covariance from summed block terms ``(N, ...)``."""
    w = drawn.sum(axis=1)
    if np.any(w < 1):
        raise ValueError("a point has no drawn samples")
    ub = np.einsum("nk,nkm->nm", drawn, u) / w[:, None]
    u2b = np.einsum("nk,nkab->nab", drawn, u2) / w[:, None, None]
    P = np.asarray(p_kept, dtype=float)[:, None]
    mt = (eq + ub) / P
    M2 = (eqq + u2b) / P[..., None]
    cov = M2 - mt[:, :, None] * mt[:, None, :]
    return centre + mt, 0.5 * (cov + np.swapaxes(cov, 1, 2))


def finalise_cv(plain: mc.BlockStats, cv: CVStats, eq, eqq, centre, p_kept,
                n_groups: int = mc.DEFAULT_GROUPS) -> tuple[mc.MonteCarloMoments, mc.MonteCarloMoments]:
    """Control-variate and plain moments of the same (antithetic) samples, each with jackknife standard errors.

    ``eq``, ``eqq`` are :func:`taylor_moments` about ``centre`` (``(N, m)``, ``(N, m, m)``);
    ``p_kept`` ``(N,)`` is ``P(A)`` in closed form. Blocks are grouped ``k -> k mod G`` as for the
    plain estimator.
    """
    if not np.array_equal(plain.blocks, cv.blocks):
        raise ValueError("plain and control-variate statistics cover different blocks")
    mean, cov = _estimate(cv.drawn, cv.u, cv.u2, eq, eqq, centre, p_kept)
    loo = mc.leave_one_group_out(cv.blocks, n_groups, lambda keep: _estimate(
        cv.drawn[:, keep], cv.u[:, keep], cv.u2[:, keep], eq, eqq, centre, p_kept))
    loo_m, loo_c = np.stack([a for a, _ in loo], axis=1), np.stack([b for _, b in loo], axis=1)
    n_used, n_rej = plain.count.sum(axis=1), plain.rejected.sum(axis=1)
    res_cv = mc.from_estimates(mean, cov, mc.jackknife_se(loo_m), n_used, n_rej, loo_m, loo_c)
    res_plain = mc.finalise(plain, n_groups)
    # antithetic pairs are not i.i.d.: the plain mean's s.e. is the jackknife one too
    res_plain.mean_se = mc.jackknife_se(res_plain.loo_mean)
    return res_cv, res_plain


def choose(res_cv: mc.MonteCarloMoments, res_plain: mc.MonteCarloMoments):
    """Per point, the control-variate moments unless they are less precise than the plain ones.

    The variance-reduction factor of a point is ``se_plain^2 / se_cv^2`` of the depth variance
    (the quantity that decides the regime near the boundary) and, reported beside it, of the
    mean depth. Where the factor is below 1 the plain estimate is kept.

    Returns
    -------
    moments : MonteCarloMoments
    used : (N,) object, "control_variate" or "plain"
    factor_var_z, factor_mean_z : (N,)
    """
    f_var = (res_plain.cov_se[:, -1, -1] / res_cv.cov_se[:, -1, -1]) ** 2
    f_mean = (res_plain.mean_se[:, -1] / res_cv.mean_se[:, -1]) ** 2
    use_cv = f_var >= 1
    pick = lambda a, b: np.where(use_cv.reshape((-1,) + (1,) * (a.ndim - 1)), a, b)  # noqa: E731
    out = mc.MonteCarloMoments(*(pick(getattr(res_cv, k), getattr(res_plain, k))
                                 for k in ("mean", "cov", "mean_se", "cov_se", "n_used", "n_rejected", "loo_mean",
                                           "loo_cov", "std_se")))
    return out, np.where(use_cv, "control_variate", "plain").astype(object), f_var, f_mean
