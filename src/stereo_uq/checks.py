"""Input validators shared by the library.

Every validator raises :class:`ValueError` whose message names the offending
argument and value; none of them prints or silently repairs its input.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "as_points",
    "check_covariance",
    "check_finite",
    "check_positive",
    "broadcast_mean_cov",
]


def check_positive(name: str, value: float, *, allow_zero: bool = False) -> float:
    """Return ``float(value)`` or raise ``ValueError`` if it is not (strictly) positive and finite."""
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a number, got {value!r}") from None
    if not np.isfinite(v) or v < 0 or (v == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise ValueError(f"{name} must be finite and {bound}, got {value!r}")
    return v


def check_finite(name: str, array) -> np.ndarray:
    """Return ``array`` as float64 or raise ``ValueError`` naming the first non-finite entry."""
    a = np.asarray(array, dtype=float)
    if not np.all(np.isfinite(a)):
        idx = tuple(int(i) for i in np.argwhere(~np.isfinite(a))[0])
        raise ValueError(f"{name} has a non-finite entry at index {idx}: {a[idx]!r}")
    return a


def as_points(name: str, array, dim: int) -> np.ndarray:
    """Return ``array`` as a float64 array of shape ``(N, dim)`` (a single ``(dim,)`` becomes ``(1, dim)``)."""
    a = np.asarray(array, dtype=float)
    if a.ndim == 1:
        a = a[None, :]
    if a.ndim != 2 or a.shape[1] != dim:
        raise ValueError(f"{name} must have shape (N, {dim}) or ({dim},), got {a.shape}")
    return a


def check_covariance(name: str, cov, dim: int | None = None, *, rtol: float = 1e-10) -> np.ndarray:
    """Validate covariance matrices of shape ``(n, n)`` or ``(N, n, n)``.

    Checks finiteness, symmetry (to ``rtol`` relative to the largest entry) and
    strict positive definiteness (a Cholesky factorisation must exist).

    Returns
    -------
    numpy.ndarray
        The covariances as float64 with their original shape.

    Raises
    ------
    ValueError
        Naming ``name``, the first offending matrix index and what is wrong.
    """
    c = np.asarray(cov, dtype=float)
    if c.ndim not in (2, 3) or c.shape[-1] != c.shape[-2]:
        raise ValueError(f"{name} must have shape (n, n) or (N, n, n), got {c.shape}")
    if dim is not None and c.shape[-1] != dim:
        raise ValueError(f"{name} must be {dim}x{dim}, got {c.shape[-2]}x{c.shape[-1]}")
    c3 = c.reshape(-1, c.shape[-1], c.shape[-1])
    finite = np.isfinite(c3).all(axis=(1, 2))
    if not finite.all():
        raise ValueError(f"{name}[{int(np.argmin(finite))}] has non-finite entries")
    scale = np.abs(c3).max(axis=(1, 2))
    asym = np.abs(c3 - np.swapaxes(c3, 1, 2)).max(axis=(1, 2))
    bad = asym > rtol * np.maximum(scale, np.finfo(float).tiny)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(f"{name}[{i}] is not symmetric (max |C - C^T| = {asym[i]:.3g})")
    # eigvalsh is robust and vectorised; positive definiteness must be strict.
    eig_min = np.linalg.eigvalsh(c3)[:, 0]
    bad = ~(eig_min > 0)
    if bad.any():
        i = int(np.argmax(bad))
        raise ValueError(
            f"{name}[{i}] is not positive definite (smallest eigenvalue {eig_min[i]:.3g})"
        )
    return c


def broadcast_mean_cov(mean, cov) -> tuple[np.ndarray, np.ndarray]:
    """Validate and broadcast a batch of Gaussians.

    Parameters
    ----------
    mean : array_like, shape (N, n) or (n,)
    cov : array_like, shape (N, n, n) or (n, n)
        A single ``(n, n)`` covariance is shared by all N means.

    Returns
    -------
    mean : ndarray, shape (N, n)
    cov : ndarray, shape (N, n, n)
    """
    m = np.asarray(mean, dtype=float)
    if m.ndim == 1:
        m = m[None, :]
    if m.ndim != 2:
        raise ValueError(f"mean must have shape (N, n) or (n,), got {m.shape}")
    m = check_finite("mean", m)
    n = m.shape[1]
    c = check_covariance("cov", cov, n)
    if c.ndim == 2:
        c = np.broadcast_to(c, (m.shape[0], n, n))
    elif c.shape[0] != m.shape[0]:
        raise ValueError(f"cov has {c.shape[0]} matrices but mean has {m.shape[0]} rows")
    return m, c
