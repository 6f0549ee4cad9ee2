"""Gaussian propagation through a non-linear function: y = f(x), x ~ N(mu, Sigma).

Every propagator has the signature ``method(func, mean, cov, ...)`` and returns
``(mean_y, cov_y)`` with shapes ``(N, m)`` and ``(N, m, m)``; ``mean`` is
``(N, n)`` (or ``(n,)``), ``cov`` is ``(N, n, n)`` (or a shared ``(n, n)``), and
``func`` maps ``(..., n) -> (..., m)``. A function value that is not finite at
an evaluation point (a stereo sigma point with disparity <= 0) raises
``ValueError``: no propagator returns NaN silently.

Memory layout: like the rig's outputs and :func:`stereo_uq.geometry.noise.pixel_covariance`,
the batched propagators (:func:`linearised`, :func:`unscented`) return arrays of the
documented shapes stored coordinate-major (``cov_y[:, i, j]`` contiguous over points),
the layout their element-wise kernels compute in; ``np.ascontiguousarray`` gives a
C-ordered copy. Inputs may be in either layout (same results, bit for bit); a
coordinate-major covariance saves one transposing copy.

Equations refer to chapter 3 of the thesis (``shared/seed``): linearisation
eqs. 3.4-3.7, the scaled unscented transform eqs. 3.8-3.14 (Julier & Uhlmann
2004; Wan & van der Merwe 2000).
"""

from __future__ import annotations

import numpy as np

from stereo_uq.propagation.undefined import UndefinedAtPoints, _refuse_non_finite, _refuse_overflow

from stereo_uq.core.checks import broadcast_mean_cov
from stereo_uq.core.cholesky import CHUNK, cholesky
from stereo_uq.core.numdiff import central_jacobian

__all__ = [
    "linearised",
    "unscented",
    "unscented_weights",
    "sigma_points",
    "second_order",
    "cubature",
    "gauss_hermite",
    "PROPAGATORS",
    "UndefinedAtPoints",
]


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
        (:func:`stereo_uq.core.numdiff.central_jacobian`).

    Returns
    -------
    mean_y : ndarray, shape (N, m)
        ``f(mu_x)`` (eq. 3.6).
    cov_y : ndarray, shape (N, m, m)
        ``J Sigma_x J^T`` (eq. 3.7).
    """
    mu, S = broadcast_mean_cov(mean, cov, check_values=False)  # values are checked chunk by chunk
    return _chunked(_linearised_kernel, mu, S, func, jacobian)


class _Outputs:
    """State of one chunked propagation: its results ``mean (N, m)`` and ``cov (N, m, m)``, stored
    coordinate-major (allocated once the first chunk knows ``m``; :meth:`chunk` gives a chunk's
    contiguous slices ``(m, size)`` and ``(m, m, size)`` for kernels to write), and the scratch
    arrays its chunks share (:meth:`scratch`)."""

    def __init__(self, N: int):
        self.N = N
        self.mean_cm = self.cov_cm = None
        self._scratch = {}

    def chunk(self, start: int, size: int, m: int):
        if self.mean_cm is None:
            self.mean_cm, self.cov_cm = np.empty((m, self.N)), np.empty((m, m, self.N))
        return self.mean_cm[:, start:start + size], self.cov_cm[:, :, start:start + size]

    def result(self):
        return self.mean_cm.T, np.moveaxis(self.cov_cm, -1, 0)

    def scratch(self, name: str, shape: tuple) -> np.ndarray:
        """An uninitialised work array, the same one for every chunk of this shape: freeing and
        re-allocating multi-MiB arrays per chunk costs page faults under glibc's default policy."""
        buf = self._scratch.get(name)
        if buf is None or buf.shape != shape:
            buf = self._scratch[name] = np.empty(shape)
        return buf


def _chunked(kernel, mu, S, *args):
    """Apply ``kernel(mu_chunk, S_chunk, offset, outputs, *args)`` to cache-sized chunks of points;
    returns ``(N, m)`` and ``(N, m, m)`` arrays (see :class:`_Outputs`)."""
    out = _Outputs(mu.shape[0])
    undefined = []  # every chunk runs, so that one error names every undefined point of the call
    for i in range(0, max(mu.shape[0], 1), CHUNK):
        try:
            kernel(mu[i:i + CHUNK], S[i:i + CHUNK], i, out, *args)
        except UndefinedAtPoints as exc:
            undefined.append(exc)
    if undefined:
        raise UndefinedAtPoints(np.concatenate([e.points for e in undefined]),
                                [t for e in undefined for t in e.templates])
    return out.result()


def _linearised_kernel(mu, S, offset, out, func, jacobian):
    y = _evaluate(func, mu[:, None, :], "mean", offset)[:, 0, :]
    J = jacobian(mu) if jacobian is not None else central_jacobian(func, mu)
    J = np.asarray(J, dtype=float)
    if J.shape != (mu.shape[0], y.shape[1], mu.shape[1]):
        raise ValueError(f"jacobian returned shape {J.shape}, expected {(mu.shape[0], y.shape[1], mu.shape[1])}")
    mean_v, cov_v = out.chunk(offset, mu.shape[0], y.shape[1])
    _sandwich_factor_cm(J, _checked_factor(S, offset, out), out=cov_v)
    mean_v[...] = y.T
    if not np.isfinite(cov_v).all():  # y is finite (checked); a non-finite or huge Jacobian
        _refuse_overflow(mean_v, cov_v, "linearised", offset, "a non-finite Jacobian or an overflow")


def _sandwich_factor_cm(J: np.ndarray, L: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``J S J^T = (J L)(J L)^T``, coordinate-major ``(m, m, N)``, for Jacobians ``J (N, m, n)`` and
    lower Cholesky factors of ``S`` stored coordinate-major, ``L (n, n, N)`` or ``(n, n, 1)`` for a
    shared covariance (as :func:`stereo_uq.core.cholesky.cholesky` returns them).

    Element-wise over points: ``(J L)_ik = sum_{a >= k} J_ia L_ak`` uses the triangle of ``L``
    (30 products per point for m = 3, n = 4 instead of the 48 of ``J S``), then one dot product
    per entry of the upper triangle, mirrored (into ``out`` if given, best contiguous).
    """
    J = np.asarray(J, dtype=float)
    N, m, n = J.shape
    if L.shape[:2] != (n, n) or L.shape[2] not in (1, N):
        raise ValueError(f"L must have shape ({n}, {n}, {N}) or ({n}, {n}, 1), got {L.shape}")
    Jc = np.moveaxis(J, 0, -1)  # (m, n, N); contiguous when J was built coordinate-major
    JL = np.empty((m, n, N))
    for k in range(n):
        np.einsum("ian,an->in", Jc[:, k:], np.broadcast_to(L[k:, k], (n - k, N)), out=JL[:, k])
    C = np.empty((m, m, N)) if out is None else out
    for i in range(m):
        for j in range(i, m):
            np.einsum("kn,kn->n", JL[i], JL[j], out=C[i, j])
            if j > i:
                C[j, i] = C[i, j]
    return C


def _checked_factor(S: np.ndarray, offset: int, work: _Outputs | None = None) -> np.ndarray:
    """Validated lower Cholesky factors of a chunk's covariances, coordinate-major ``(n, n, N)``,
    or ``(n, n, 1)`` when one covariance is broadcast to all points (in ``work``'s scratch)."""
    S = S[:1] if S.strides[0] == 0 else S
    buf = None if work is None else work.scratch("L", (S.shape[1], S.shape[2], S.shape[0]))
    return cholesky(S, offset=offset, out=buf)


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


def _sigma_points_cm(mu: np.ndarray, S: np.ndarray, c: float, offset: int = 0,
                     work: _Outputs | None = None) -> np.ndarray:
    """Sigma points of validated inputs, coordinate-major ``(n, 2n+1, N)`` (see :func:`sigma_points`),
    in ``work``'s scratch if given."""
    N, n = mu.shape
    L = _checked_factor(S, offset, work)  # (n, n, N or 1); validates S; our own array
    L *= np.sqrt(c)
    X = np.empty((n, 2 * n + 1, N)) if work is None else work.scratch("X", (n, 2 * n + 1, N))
    X[:, 0] = mu.T
    muc = X[:, :1]  # (n, 1, N)
    # X[k, 1 + i] = mu_k + sqrt(c) L[k, i]: the whole block of n sigma points in one call each
    np.add(muc, L, out=X[:, 1:n + 1])
    np.subtract(muc, L, out=X[:, n + 1:])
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

    Points are processed in chunks of :data:`stereo_uq.core.cholesky.CHUNK`; ``func``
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
    return _chunked(_unscented_kernel, mu, S, func, mu.shape[1] + lam, wm[1], beta - alpha**2, "sigma points", "unscented")


def _unscented_kernel(mu, S, offset, out, func, c, w, wc0_extra, label, method):
    N = mu.shape[0]
    X = _sigma_points_cm(mu, S, c, offset, out)  # (n, P, N)
    Y = np.asarray(func(np.moveaxis(X, 0, -1)), dtype=float)  # (P, N, m)
    Yc = np.moveaxis(Y, -1, 0)  # (m, P, N); contiguous for coordinate-major outputs
    m, P = Yc.shape[:2]
    # E = [D_1 .. D_2n, r delta] with D_i = Y_i - Y_0, (m, 2n+1, N), written into the sigma points'
    # memory (no longer needed, and in cache) unless func returned a view of it
    reuse = m <= X.shape[0] and not np.may_share_memory(Y, X)
    E = X[:m] if reuse else np.empty((m, P, N))
    D = np.subtract(Yc[:, 1:, :], Yc[:, :1, :], out=E[:, :P - 1])
    delta = D.sum(axis=1)
    delta *= w  # (m, N)
    mean_v, cov_v = out.chunk(offset, N, m)
    mean_y = np.add(Yc[:, 0, :], delta, out=mean_v)
    # cov = w (sum_i D_i D_i^T + (wc0_extra / w) delta delta^T): with a non-negative factor the
    # delta term is one more row of E, r = sqrt(wc0_extra / w), and each entry is one dot product
    ratio = wc0_extra / w
    if ratio >= 0:
        np.multiply(delta, np.sqrt(ratio), out=E[:, P - 1])
        rows, e = E, None
    else:
        rows, e = D, ratio * delta
    for j in range(m):
        for k in range(j, m):
            G = np.einsum("pn,pn->n", rows[j], rows[k], out=cov_v[j, k])
            if e is not None:
                G += e[j] * delta[k]
            G *= w
            if k > j:
                cov_v[k, j] = G
    # a NaN or inf in any Y_i reaches the mean; finite values can still overflow in D or D D^T
    if not (np.isfinite(mean_y).all() and np.isfinite(cov_v).all()):
        _refuse_non_finite(~np.isfinite(Yc).all(axis=(0, 1)), label, offset)
        _refuse_overflow(mean_y, cov_v, method, offset, "overflow")


def cubature(func, mean, cov):
    """Third-degree spherical-radial cubature rule (Arasaratnam & Haykin 2009).

    ``2n`` points ``mu +- sqrt(n) L[:, i]`` with equal weights ``1/(2n)``: exactly :func:`unscented`
    with ``alpha = 1, beta = 0, kappa = 0`` (``lambda = 0``, so the centre point has weight 0), and
    computed by it; ``func`` also sees the mean, where it is always defined.

    Returns
    -------
    mean_y : ndarray, shape (N, m)
    cov_y : ndarray, shape (N, m, m)
    """
    mu, S = broadcast_mean_cov(mean, cov, check_values=False)
    n = mu.shape[1]
    return _chunked(_unscented_kernel, mu, S, func, float(n), 1.0 / (2 * n), -1.0, "cubature points", "cubature")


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
    L = np.moveaxis(cholesky(S), -1, 0)  # point-major view (N, n, n)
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
