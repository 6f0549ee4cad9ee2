"""The exact density of rectified triangulation, and a moment-free divergence estimated from samples.

Exact density
-------------
For a rectified rig the output ``(X, Y, Z)`` depends on the pixels only through
``w = (uL, v_bar, d)``, a linear map ``w = A x`` of the Gaussian pixels, so ``w`` is
Gaussian ``N(A mu, A S A^T)`` (for an elliptical noise model, :class:`stereo_uq.geometry.noise.NoiseModel`,
elliptical of the same kind with that scale, and below ``N`` is its density). The map ``w -> y`` is a
bijection for ``d > 0`` with inverse ``w = (cx + f X/Z, cy + f Y/Z, f b / Z)`` whose Jacobian is triangular with
``|det dw/dy| = f^3 b / Z^4``. Hence, on the declared estimand (``d > d_min``,
:mod:`stereo_uq.geometry.estimand`),

    p(y) = N(w(y); A mu, A S A^T) f^3 b / Z^4 / P(d > d_min),   0 < Z < f b / d_min

and 0 elsewhere. In inverse depth ``iota = (X/Z, Y/Z, 1/Z)`` the map is affine,
``w = (cx + f alpha, cy + f beta, f b rho)``, and ``p(iota)`` is a Gaussian truncated to
``rho > d_min / (f b)`` (``|det| = f^3 b``, constant).

Hellinger distance from samples
-------------------------------
For a method's Gaussian ``q`` and samples ``y_s ~ p`` (the Monte Carlo's accepted
samples), ``BC = int sqrt(p q) = E_p[sqrt(q/p)]`` and ``H^2 = 1 - BC``. The
estimator ``r_s = sqrt(q(y_s) / p(y_s))`` has ``Var_p[r] = int_{p > 0} q - BC^2 <= 1``:
its variance is bounded at every point, however heavy the tails of ``p``, unlike
any moment-based divergence. :func:`hellinger_from_sums` turns the sums of
``r - 1`` (accumulated block by block) into ``H`` and its standard error.
The distance is invariant under a change of variables, so a Gaussian in
inverse depth is compared with ``p`` in the same way, in its own coordinates.
"""

from __future__ import annotations

import numpy as np

from stereo_uq.core.cholesky import whiten_rows
from stereo_uq.geometry.estimand import check_d_min
from stereo_uq.geometry.noise import GAUSSIAN, NoiseModel
from stereo_uq.geometry.rectified import RectifiedStereo

__all__ = ["disparity_coordinates", "log_density", "gaussian_log_density", "hellinger_terms",
           "hellinger_from_sums", "REPRESENTATIONS"]

REPRESENTATIONS = ("cartesian", "inverse_depth")
_A = np.array([[1.0, 0, 0, 0], [0, 0.5, 0, 0.5], [1.0, 0, -1.0, 0]])  # (uL, v_bar, d) = A x
_LOG_2PI = np.log(2 * np.pi)


def disparity_coordinates(mean_px, cov_px) -> tuple[np.ndarray, np.ndarray]:
    """Mean ``(3,)`` and covariance ``(3, 3)`` of ``w = (uL, v_bar, d)`` for pixels ``N(mean_px, cov_px)``."""
    mu, S = np.asarray(mean_px, dtype=float), np.asarray(cov_px, dtype=float)
    if mu.shape != (4,) or S.shape != (4, 4):
        raise ValueError(f"mean_px must be (4,) and cov_px (4, 4), got {mu.shape} and {S.shape}")
    return _A @ mu, _A @ S @ _A.T


def gaussian_log_density(points, mean, cov) -> np.ndarray:
    """``log N(points; mean, cov)`` for points ``(S, m)`` (any memory layout), mean ``(m,)``, cov ``(m, m)``."""
    P = np.asarray(points, dtype=float)
    L = np.linalg.cholesky(np.asarray(cov, dtype=float))
    z = whiten_rows(L, P - np.asarray(mean, dtype=float)).T
    m = P.shape[-1]
    return -0.5 * np.einsum("ij,ij->j", z, z) - np.log(np.diagonal(L)).sum() - 0.5 * m * _LOG_2PI


def log_density(stereo: RectifiedStereo, mean_px, cov_px, points, d_min_px: float,
                representation: str = "cartesian", noise: NoiseModel = GAUSSIAN) -> np.ndarray:
    """Exact log density of one point's triangulated distribution on the declared estimand.

    Parameters
    ----------
    stereo : RectifiedStereo
    mean_px : array_like, shape (4,)
        Mean pixels ``(uL, vL, uR, vR)``.
    cov_px : array_like, shape (4, 4)
        Pixel covariance (pixels^2).
    points : array_like, shape (S, 3)
        Cartesian ``(X, Y, Z)`` in metres, or ``(alpha, beta, rho)`` (1, 1, 1/m)
        for ``representation="inverse_depth"``. Any memory layout.
    d_min_px : float
        The estimand's disparity bound (> 0).
    representation : {"cartesian", "inverse_depth"}
    noise : NoiseModel
        The pixel noise model (``cov_px`` its scale). For an elliptical model ``w`` is elliptical of
        the same kind (:meth:`stereo_uq.geometry.noise.NoiseModel.log_pdf`); the empirical model has no density.

    Returns
    -------
    ndarray, shape (S,)
        ``log p``; ``-inf`` outside the support (``d <= d_min``).
    """
    if representation not in REPRESENTATIONS:
        raise ValueError(f"representation must be one of {REPRESENTATIONS}, got {representation!r}")
    d_min = check_d_min(d_min_px, "d_min_px")
    f, b = stereo.focal_px, stereo.baseline_m
    P = np.asarray(points, dtype=float)
    if P.ndim != 2 or P.shape[1] != 3:
        raise ValueError(f"points must have shape (S, 3), got {P.shape}")
    m_w, C_w = disparity_coordinates(mean_px, cov_px)
    if representation == "cartesian":
        Z = P[:, 2]
        inside = Z > 0
        inv_z = np.where(inside, 1.0 / np.where(inside, Z, 1.0), 0.0)
        w = np.column_stack([stereo.cx + f * P[:, 0] * inv_z, stereo.cy + f * P[:, 1] * inv_z, f * b * inv_z])
        log_jac = np.log(f**3 * b) + 4 * np.log(np.where(inside, inv_z, 1.0))
    else:
        w = np.column_stack([stereo.cx + f * P[:, 0], stereo.cy + f * P[:, 1], f * b * P[:, 2]])
        inside = np.ones(len(P), bool)
        log_jac = np.full(len(P), np.log(f**3 * b))
    inside &= w[:, 2] > d_min
    log_kept = np.log(noise.kept_probability(m_w[2], np.sqrt(C_w[2, 2]), d_min))
    log_w = gaussian_log_density(w, m_w, C_w) if noise.is_gaussian else noise.log_pdf(w, m_w, C_w)
    out = log_w + log_jac - log_kept
    return np.where(inside, out, -np.inf)


def hellinger_terms(log_q, log_p) -> np.ndarray:
    """``r - 1 = sqrt(q / p) - 1`` per sample (computed with ``expm1`` so that tiny distances keep their digits).

    ``log_p`` must be finite (samples come from ``p``); ``log_q`` may be ``-inf``.
    """
    log_p = np.asarray(log_p, dtype=float)
    if not np.isfinite(log_p).all():
        raise ValueError("the exact log density is not finite at a sample: samples must come from the estimand's support")
    return np.expm1(0.5 * (np.asarray(log_q, dtype=float) - log_p))


def hellinger_from_sums(n, sum_e, sum_e2) -> tuple[np.ndarray, np.ndarray]:
    """Hellinger distance ``H`` and its standard error from ``n`` samples' sums of ``e = r - 1`` and ``e^2``.

    ``H^2 = -mean(e)`` (clipped at 0 for the point estimate), ``se(H^2) = sd(e) / sqrt(n)``, and
    ``se(H) = se(H^2) / (2 max(H, sqrt(se(H^2))))`` (the delta method, floored where ``H`` is within
    its own noise of 0). Shapes broadcast.
    """
    n = np.asarray(n, dtype=float)
    if np.any(n < 2):
        raise ValueError("the Hellinger estimate needs at least 2 samples per point")
    mean_e = np.asarray(sum_e, dtype=float) / n
    var_e = np.clip((np.asarray(sum_e2, dtype=float) - n * mean_e**2) / (n - 1), 0.0, None)
    se_h2 = np.sqrt(var_e / n)
    h = np.sqrt(np.clip(-mean_e, 0.0, 1.0))
    return h, se_h2 / (2 * np.maximum(h, np.sqrt(se_h2)) + 1e-300)
