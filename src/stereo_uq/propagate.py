"""Gaussian propagation through a non-linear function: y = f(x), x ~ N(mu, Sigma).

Every propagator has the signature ``method(func, mean, cov, ...)`` and returns
``(mean_y, cov_y)`` with shapes ``(N, m)`` and ``(N, m, m)``; ``mean`` is
``(N, n)`` (or ``(n,)``), ``cov`` is ``(N, n, n)`` (or a shared ``(n, n)``), and
``func`` maps ``(..., n) -> (..., m)``. A function value that is not finite at
an evaluation point (a stereo sigma point with disparity <= 0) raises
``ValueError``: no propagator returns NaN silently.

Equations refer to chapter 3 of the thesis (``shared/seed``): linearisation
eqs. 3.4-3.7, the scaled unscented transform eqs. 3.8-3.14 (Julier & Uhlmann
2004; Wan & van der Merwe 2000).
"""

from __future__ import annotations

import numpy as np

from .checks import CHUNK, batched_cholesky, broadcast_mean_cov, checked_cholesky_cm, sandwich
from .numdiff import central_jacobian

__all__ = [
    "linearised",
    "unscented",
    "unscented_weights",
    "sigma_points",
    "second_order",
    "cubature",
    "gauss_hermite",
    "PROPAGATORS",
]


def _cholesky(cov: np.ndarray) -> np.ndarray:
    return batched_cholesky(cov)


def _refuse_non_finite(bad: np.ndarray, what: str, offset: int = 0) -> None:
    """Raise ``ValueError`` naming the points (``offset`` + index) where ``bad`` is True."""
    if bad.any():
        idx = offset + np.flatnonzero(bad)
        raise ValueError(
            f"func is not finite at the {what} of point(s) {idx[:10].tolist()}"
            f"{' ...' if idx.size > 10 else ''} (for stereo: disparity <= 0 there)"
        )


def _evaluate(func, points: np.ndarray, what: str, offset: int = 0) -> np.ndarray:
    """Evaluate ``func`` on ``(N, P, n)`` points -> ``(N, P, m)``, refusing non-finite values."""
    N, P, n = points.shape
    y = np.asarray(func(points.reshape(N * P, n)), dtype=float)
    y = y.reshape(N, P, -1)
    _refuse_non_finite(~np.isfinite(y).all(axis=(1, 2)), what, offset)
    return y


def _weighted_moments(y: np.ndarray, w: np.ndarray):
    """Mean ``(N, m)`` and covariance ``(N, m, m)`` of points ``y (N, P, m)`` with positive weights
    ``w (P,)`` summing to one (cubature, Gauss-Hermite): deviations are taken about the mean."""
    mean = np.einsum("p,npm->nm", w, y)
    D = y - mean[:, None, :]
    cov = np.einsum("p,npi,npj->nij", w, D, D)
    return mean, 0.5 * (cov + np.swapaxes(cov, 1, 2))


def linearised(func, mean, cov, jacobian=None):
    """First-order (EKF) propagation, eqs. 3.4-3.7.

    Parameters
    ----------
    func : callable, ``(..., n) -> (..., m)``
    mean : array_like, shape (N, n) or (n,)
    cov : array_like, shape (N, n, n) or (n, n)
    jacobian : callable, ``(..., n) -> (..., m, n)``, optional
        Analytic Jacobian; by default a central-difference Jacobian
        (:func:`stereo_uq.numdiff.central_jacobian`).

    Returns
    -------
    mean_y : ndarray, shape (N, m)
        ``f(mu_x)`` (eq. 3.6).
    cov_y : ndarray, shape (N, m, m)
        ``J Sigma_x J^T`` (eq. 3.7).
    """
    mu, S = broadcast_mean_cov(mean, cov)
    return _chunked(_linearised_kernel, mu, S, func, jacobian)


def _chunked(kernel, mu, S, *args):
    """Apply ``kernel(mu_chunk, S_chunk, offset, *args) -> (mean, cov)`` to cache-sized chunks of points."""
    if mu.shape[0] <= CHUNK:
        return kernel(mu, S, 0, *args)
    parts = [kernel(mu[i:i + CHUNK], S[i:i + CHUNK], i, *args) for i in range(0, mu.shape[0], CHUNK)]
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


def _linearised_kernel(mu, S, offset, func, jacobian):
    y = _evaluate(func, mu[:, None, :], "mean", offset)[:, 0, :]
    J = jacobian(mu) if jacobian is not None else central_jacobian(func, mu)
    J = np.asarray(J, dtype=float)
    if J.shape != (mu.shape[0], y.shape[1], mu.shape[1]):
        raise ValueError(f"jacobian returned shape {J.shape}, expected {(mu.shape[0], y.shape[1], mu.shape[1])}")
    return y, sandwich(J, S)


def unscented_weights(n: int, alpha: float = 1.0, beta: float = 2.0, kappa: float = 0.0):
    """Scaled-UT parameters, eqs. 3.9-3.11.

    Returns
    -------
    lam : float
        ``alpha^2 (n + kappa) - n`` (eq. 3.9).
    wm, wc : ndarray, shape (2n + 1,)
        Mean and covariance weights (eqs. 3.10, 3.11).

    Raises
    ------
    ValueError
        If ``alpha <= 0`` or ``n + lambda <= 0`` (the sigma points would not exist).
    """
    if not (np.isfinite(alpha) and alpha > 0):
        raise ValueError(f"alpha must be > 0, got {alpha!r}")
    if not (np.isfinite(beta) and np.isfinite(kappa)):
        raise ValueError(f"beta and kappa must be finite, got beta={beta!r}, kappa={kappa!r}")
    lam = alpha**2 * (n + kappa) - n
    c = n + lam
    if not c > 0:
        raise ValueError(f"n + lambda must be > 0, got {c!r} (n={n}, alpha={alpha}, kappa={kappa})")
    wm = np.full(2 * n + 1, 1.0 / (2 * c))
    wc = wm.copy()
    wm[0] = lam / c
    wc[0] = lam / c + (1 - alpha**2 + beta)
    return lam, wm, wc


def _sigma_points_cm(mu: np.ndarray, S: np.ndarray, c: float, offset: int = 0) -> np.ndarray:
    """Sigma points of validated inputs, coordinate-major ``(n, 2n+1, N)`` (see :func:`sigma_points`)."""
    N, n = mu.shape
    shared = S.strides[0] == 0  # one covariance broadcast to all points
    Lc = checked_cholesky_cm(S[:1] if shared else S, offset=offset)  # (n, n, N or 1); validates S
    muc = np.ascontiguousarray(mu.T)
    X = np.empty((n, 2 * n + 1, N))
    X[:, 0, :] = muc
    r = np.sqrt(c)
    for i in range(n):
        col = r * Lc[:, i, :]  # column i of L for every point, (n, N or 1)
        np.add(muc, col, out=X[:, 1 + i, :])
        np.subtract(muc, col, out=X[:, 1 + n + i, :])
    return X


def sigma_points(mean, cov, alpha: float = 1.0, kappa: float = 0.0) -> np.ndarray:
    """Sigma points of eq. 3.8, shape ``(N, 2n+1, n)``.

    Point 0 is the mean, points ``1..n`` are ``mu + sqrt(n+lambda) L[:, i]`` and
    points ``n+1..2n`` are ``mu - sqrt(n+lambda) L[:, i]``, with ``L`` the lower
    Cholesky factor of ``Sigma`` (``L L^T = Sigma``).
    """
    mu, S = broadcast_mean_cov(mean, cov)
    n = mu.shape[1]
    lam, _, _ = unscented_weights(n, alpha, 0.0, kappa)
    return np.moveaxis(_sigma_points_cm(mu, S, n + lam), 0, -1).swapaxes(0, 1)


def unscented(func, mean, cov, alpha: float = 1.0, beta: float = 2.0, kappa: float = 0.0):
    """Scaled unscented transform, eqs. 3.8-3.14, batched over points.

    Parameters
    ----------
    func : callable, ``(..., n) -> (..., m)``
        Called on the ``(2n+1) N`` sigma points of a chunk of ``N`` points as an
        array of shape ``(2n+1, N, n)``.
    mean : array_like, shape (N, n) or (n,)
    cov : array_like, shape (N, n, n) or (n, n)
    alpha, beta, kappa : float
        Spread, prior-knowledge and secondary scaling parameters; ``alpha > 0``
        and ``n + lambda = alpha^2 (n + kappa) > 0``.

    Points are processed in chunks of :data:`stereo_uq.checks.CHUNK`; ``func``
    is called once per chunk.

    Returns
    -------
    mean_y : ndarray, shape (N, m)
        Eq. 3.13.
    cov_y : ndarray, shape (N, m, m)
        Eq. 3.14.

    Notes
    -----
    Eqs. 3.13-3.14 are evaluated in the algebraically identical form
    ``mu = Y0 + sum_{i>=1} W_i (Y_i - Y0)`` and
    ``Sigma = sum_{i>=1} W_i D_i D_i^T + (beta - alpha^2) delta delta^T``
    (``D_i = Y_i - Y0``, ``delta = mu - Y0``, ``W_i = 1 / (2(n + lambda))``):
    the weight ``W_0`` (about -1e6 at alpha = 1e-3) never multiplies a large
    number. Sigma points are stored coordinate-major so that every pass over
    them is contiguous in memory.
    """
    mu, S = broadcast_mean_cov(mean, cov, check_values=False)  # values are checked chunk by chunk
    lam, wm, _ = unscented_weights(mu.shape[1], alpha, beta, kappa)
    return _chunked(_unscented_kernel, mu, S, func, mu.shape[1] + lam, wm[1], beta - alpha**2)


def _unscented_kernel(mu, S, offset, func, c, w, wc0_extra):
    N = mu.shape[0]
    X = _sigma_points_cm(mu, S, c, offset)  # (n, P, N)
    Y = np.asarray(func(np.moveaxis(X, 0, -1)), dtype=float)  # (P, N, m)
    Yc = np.moveaxis(Y, -1, 0)  # (m, P, N); contiguous for coordinate-major outputs
    _refuse_non_finite(~np.isfinite(Yc).all(axis=(0, 1)), "sigma points", offset)
    m = Yc.shape[0]
    D = Yc[:, 1:, :] - Yc[:, :1, :]  # (m, 2n, N)
    delta = w * D.sum(axis=1)  # (m, N)
    mean_y = (Yc[:, 0, :] + delta).T
    cov_y = np.empty((N, m, m))
    for j in range(m):
        for k in range(j, m):
            v = w * np.einsum("pn,pn->n", D[j], D[k]) + wc0_extra * delta[j] * delta[k]
            cov_y[:, j, k] = cov_y[:, k, j] = v
    return mean_y, cov_y


def cubature(func, mean, cov):
    """Third-degree spherical-radial cubature rule (Arasaratnam & Haykin 2009).

    ``2n`` points ``mu +- sqrt(n) L[:, i]`` with equal weights ``1/(2n)``; this
    equals :func:`unscented` with ``alpha=1, beta=0, kappa=0``.

    Returns
    -------
    mean_y : ndarray, shape (N, m)
    cov_y : ndarray, shape (N, m, m)
    """
    mu, S = broadcast_mean_cov(mean, cov)
    n = mu.shape[1]
    L = _cholesky(S)
    cols = np.sqrt(n) * np.swapaxes(L, 1, 2)
    X = np.concatenate([mu[:, None, :] + cols, mu[:, None, :] - cols], axis=1)
    Y = _evaluate(func, X, "cubature points")
    return _weighted_moments(Y, np.full(2 * n, 1.0 / (2 * n)))


def gauss_hermite(func, mean, cov, order: int = 5):
    """Tensor-product Gauss-Hermite quadrature of the mean and covariance of f(x).

    Uses ``order`` probabilists' Hermite nodes per dimension
    (:func:`numpy.polynomial.hermite_e.hermegauss`), ``order**n`` points mapped
    through the Cholesky factor; exact for polynomials of degree ``2 order - 1``.

    Returns
    -------
    mean_y : ndarray, shape (N, m)
    cov_y : ndarray, shape (N, m, m)
    """
    order = int(order)
    if order < 1:
        raise ValueError(f"order must be >= 1, got {order}")
    mu, S = broadcast_mean_cov(mean, cov)
    n = mu.shape[1]
    if order**n > 200_000:
        raise ValueError(f"order**n = {order**n} quadrature points is too many (order={order}, n={n})")
    nodes, weights = np.polynomial.hermite_e.hermegauss(order)
    weights = weights / np.sqrt(2 * np.pi)
    grid = np.stack(np.meshgrid(*([nodes] * n), indexing="ij"), axis=-1).reshape(-1, n)
    w = np.prod(np.stack(np.meshgrid(*([weights] * n), indexing="ij"), axis=-1).reshape(-1, n), axis=1)
    L = _cholesky(S)
    X = mu[:, None, :] + grid[None, :, :] @ np.swapaxes(L, 1, 2)
    Y = _evaluate(func, X, "Gauss-Hermite nodes")
    return _weighted_moments(Y, w / w.sum())


def second_order(func, mean, cov, jacobian, hessian):
    """Second-order Taylor propagation for Gaussian input (Gelb 1974, sec. 6.1).

    ``mean_k = f_k(mu) + 1/2 tr(H_k Sigma)`` and
    ``cov_ij = (J Sigma J^T)_ij + 1/2 tr(H_i Sigma H_j Sigma)``.

    Parameters
    ----------
    jacobian : callable, ``(..., n) -> (..., m, n)``
    hessian : callable, ``(..., n) -> (..., m, n, n)``

    Returns
    -------
    mean_y : ndarray, shape (N, m)
    cov_y : ndarray, shape (N, m, m)
    """
    mu, S = broadcast_mean_cov(mean, cov)
    y = _evaluate(func, mu[:, None, :], "mean")[:, 0, :]
    J = np.asarray(jacobian(mu), dtype=float)
    H = np.asarray(hessian(mu), dtype=float)
    HS = H @ S[:, None, :, :]  # (N, m, n, n)
    mean_y = y + 0.5 * np.trace(HS, axis1=2, axis2=3)
    cov_y = J @ S @ np.swapaxes(J, 1, 2) + 0.5 * np.einsum("niab,njba->nij", HS, HS)
    return mean_y, 0.5 * (cov_y + np.swapaxes(cov_y, 1, 2))


#: Registered propagators: name -> (function, needs) where ``needs`` lists the
#: model derivatives the function takes as keyword arguments.
PROPAGATORS = {
    "linearised": (linearised, ("jacobian",)),
    "unscented": (unscented, ()),
    "second_order": (second_order, ("jacobian", "hessian")),
    "cubature": (cubature, ()),
    "gauss_hermite": (gauss_hermite, ()),
}
