"""Semi-analytic reference moments of rectified triangulation by 1-D quadrature over disparity.

For a rectified rig with Gaussian pixels ``x = (uL, vL, uR, vR) ~ N(mu, S)``
the outputs are ``(X, Y, Z) = b / d * (uL - cx, v_bar - cy, f)`` with
``d = uL - uR``. Conditioned on ``d``, ``w = (uL, v_bar)`` is Gaussian with a
mean linear in ``d`` and a constant covariance, so every first and second
moment of ``(X, Y, Z)`` restricted to ``d > d_min`` is a 1-D integral

    E[g] = int_{d_min}^inf p(d) E[g | d] dd / P(d > d_min)

of ``p(d)`` times ``d^-1`` or ``d^-2`` times a quadratic in ``d``, computed by
adaptive Gauss-Kronrod quadrature (:func:`scipy.integrate.quad`).

Where moments do not exist
--------------------------
Without truncation ``E[Z]`` is infinite for Gaussian disparity (``p(0) > 0``
and ``int 1/d`` diverges at 0). The moments computed here are those of the
declared estimand ``d > d_min`` (:mod:`stereo_uq.geometry.estimand`), the same
conditioning the Monte Carlo applies; they depend on ``d_min`` through
``p(d_min) / d_min`` terms, negligible only while ``d / sigma_d`` is large.
"""

from __future__ import annotations

from functools import partial

import numpy as np

from stereo_uq.core.checks import broadcast_mean_cov
from stereo_uq.core.distributions import norm_pdf, norm_sf
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, check_d_min
from stereo_uq.geometry.rectified import RectifiedStereo

__all__ = ["rectified_moments"]


def _conditional(mu, S):
    """Affine map of (uL, v_bar) given d, and its conditional covariance."""
    A = np.array([[1.0, 0, -1.0, 0], [1.0, 0, 0, 0], [0, 0.5, 0, 0.5]])  # rows: d, uL, v_bar
    m = A @ mu
    C = A @ S @ A.T
    var_d = C[0, 0]
    gain = C[1:, 0] / var_d  # E[w | d] = m_w + gain (d - m_d)
    cond = C[1:, 1:] - np.outer(C[1:, 0], C[0, 1:]) / var_d
    return m[0], np.sqrt(var_d), m[1:], gain, cond


def rectified_moments(stereo: RectifiedStereo, mean, cov, d_min: float = DEFAULT_D_MIN_PX, width: float = 40.0):
    """Mean and covariance of rectified triangulation truncated to ``d > d_min``.

    Parameters
    ----------
    stereo : RectifiedStereo
    mean : array_like, shape (N, 4) or (4,)
    cov : array_like, shape (N, 4, 4) or (4, 4)
    d_min : float
        The estimand's disparity bound in pixels (> 0; the Monte Carlo rejects ``d <= d_min``).
    width : float
        Upper integration limit ``mu_d + width * sigma_d``.

    Returns
    -------
    mean_y : ndarray, shape (N, 3)
    cov_y : ndarray, shape (N, 3, 3)
    p_kept : ndarray, shape (N,)
        ``P(d > d_min)``.
    """
    from scipy import integrate  # lazily: keeps pipeline start-up fast

    d_min = check_d_min(d_min, "d_min")
    mu, S = broadcast_mean_cov(mean, cov)
    f, b, cx, cy = stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy
    N = mu.shape[0]
    out_m, out_c, kept = np.empty((N, 3)), np.empty((N, 3, 3)), np.empty(N)
    for i in range(N):  # a few quadratures per point; the reference is for tests and checks, not hot paths
        md, sd, mw, gain, cond = _conditional(mu[i], S[i])
        pdf = partial(norm_pdf, loc=md, scale=sd)  # scipy.stats.norm(md, sd).pdf, without importing scipy.stats
        lo, hi = max(d_min, md - width * sd), md + width * sd
        pts = [p for p in (md - sd, md, md + sd) if lo < p < hi]

        def E(g):
            return integrate.quad(lambda d: pdf(d) * g(d), lo, hi, points=pts or None, epsabs=0, epsrel=1e-11, limit=500)[0]

        P = norm_sf(d_min, md, sd)
        ew = lambda d: mw + gain * (d - md) - np.array([cx, cy])  # noqa: E731  E[(uL - cx, v_bar - cy) | d]
        first = lambda d: b / d * np.array([*ew(d), f])  # noqa: E731
        m = np.array([E(lambda d, k=k: first(d)[k]) for k in range(3)]) / P

        def second(d, j, k):
            e = np.array([*ew(d), f])
            c = np.zeros((3, 3))
            c[:2, :2] = cond
            return (b / d) ** 2 * (c[j, k] + e[j] * e[k])

        M2 = np.empty((3, 3))
        for j in range(3):
            for k in range(j, 3):
                M2[j, k] = M2[k, j] = E(lambda d, j=j, k=k: second(d, j, k)) / P
        out_m[i], out_c[i], kept[i] = m, M2 - np.outer(m, m), P
    return out_m, out_c, kept
