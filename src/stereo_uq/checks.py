"""Input validators shared by the library.

Every validator raises :class:`ValueError` whose message names the offending
argument and value; none of them prints or silently repairs its input.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "batched_cholesky",
    "sandwich",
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


def check_covariance(name: str, cov, dim: int | None = None, *, rtol: float = 1e-10, offset: int = 0) -> np.ndarray:
    """Validate covariance matrices of shape ``(n, n)`` or ``(N, n, n)``.

    Checks finiteness, symmetry (``|C_ij - C_ji| <= rtol sqrt(|C_ii C_jj|)``)
    and strict positive definiteness (every Cholesky pivot must be > 0).

    ``offset`` is added to matrix indices in messages (for chunked callers).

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
    if c3.shape[-1] <= _SMALL_N and c3.shape[0] > 1:
        for start in range(0, c3.shape[0], CHUNK):
            checked_cholesky_cm(c3[start:start + CHUNK], name, rtol, offset + start)
    else:
        _check_values(c3, name, rtol, offset)
        batched_cholesky(c3, name=name, offset=offset)
    return c


#: Largest dimension for which the element-wise (vectorised over matrices) kernels are used.
_SMALL_N = 8
#: Points processed together by batched kernels: large enough to amortise Python overhead,
#: small enough that a chunk's (N, n, n) arrays stay in cache.
CHUNK = 16384


def _require_finite(c3, name, offset):
    if not np.isfinite(c3).all():  # one whole-stack reduction; per-matrix work only to name the failure
        raise ValueError(f"{name}[{offset + int(np.argmin(np.isfinite(c3).all(axis=(1, 2))))}] has non-finite entries")


def _check_values(c3, name, rtol, offset):
    _require_finite(c3, name, offset)
    asym = np.abs(c3 - np.swapaxes(c3, 1, 2))
    d = np.sqrt(np.abs(np.diagonal(c3, axis1=1, axis2=2)))
    bad = ~(asym <= rtol * d[:, :, None] * d[:, None, :]).all(axis=(1, 2))
    if bad.any():
        k = int(np.argmax(bad))
        raise ValueError(f"{name}[{offset + k}] is not symmetric (max |C - C^T| = {asym[k].max():.3g})")


def checked_cholesky_cm(c3: np.ndarray, name: str = "cov", rtol: float = 1e-10, offset: int = 0) -> np.ndarray:
    """Validate ``(M, n, n)`` covariances (finite, symmetric, positive definite) and return their
    lower Cholesky factors coordinate-major, ``(n, n, M)``; messages name ``name[offset + k]``."""
    _require_finite(c3, name, offset)
    n = c3.shape[-1]
    cm = np.ascontiguousarray(np.moveaxis(c3, 0, -1))  # (n, n, M): every entry a contiguous array
    for i in range(n):
        for j in range(i + 1, n):
            bad = ~(np.abs(cm[i, j] - cm[j, i]) <= rtol * np.sqrt(np.abs(cm[i, i] * cm[j, j])))
            if bad.any():
                k = int(np.argmax(bad))
                raise ValueError(f"{name}[{offset + k}] is not symmetric (|C[{i},{j}] - C[{j},{i}]| = "
                                 f"{abs(cm[i, j, k] - cm[j, i, k]):.3g})")
    return _cholesky_cm(cm, c3, name, offset)


def _not_pd_error(name: str, S3: np.ndarray, bad: np.ndarray, offset: int = 0) -> ValueError:
    i = int(np.argmax(bad))
    eig_min = np.linalg.eigvalsh(S3[i])[0]
    return ValueError(f"{name}[{offset + i}] is not positive definite (smallest eigenvalue {eig_min:.3g})")


def cholesky_coordinate_major(S3: np.ndarray, name: str = "cov", offset: int = 0) -> np.ndarray:
    """Lower Cholesky factors of ``(M, n, n)`` matrices, returned coordinate-major ``(n, n, M)``.

    Element-wise Cholesky-Banachiewicz over all M matrices at once (each entry
    is one contiguous length-M array), much faster than a per-matrix LAPACK
    call for small n. Raises ``ValueError`` naming the first matrix with a
    non-positive pivot (not strictly positive definite).
    """
    return _cholesky_cm(np.ascontiguousarray(np.moveaxis(S3, 0, -1)), S3, name, offset)


def _cholesky_cm(Sc: np.ndarray, S3: np.ndarray, name: str, offset: int) -> np.ndarray:
    n = Sc.shape[0]
    L = np.zeros_like(Sc)
    for i in range(n):
        for j in range(i + 1):
            acc = Sc[i, j].copy()
            for k in range(j):
                acc -= L[i, k] * L[j, k]
            if i == j:
                bad = ~(acc > 0)
                if bad.any():
                    raise _not_pd_error(name, S3, bad, offset)
                L[i, i] = np.sqrt(acc)
            else:
                L[i, j] = acc / L[j, j]
    return L


def batched_cholesky(S, name: str = "cov", offset: int = 0) -> np.ndarray:
    """Lower Cholesky factors of ``(..., n, n)`` matrices (``L L^T = S``), same shape.

    Raises
    ------
    ValueError
        Naming ``name`` and the first matrix that is not strictly positive definite.
    """
    S = np.asarray(S, dtype=float)
    S3 = S.reshape(-1, S.shape[-1], S.shape[-1])
    if S.shape[-1] <= _SMALL_N and S3.shape[0] > 1:
        return np.moveaxis(cholesky_coordinate_major(S3, name, offset), -1, 0).reshape(S.shape)
    try:
        return np.linalg.cholesky(S)
    except np.linalg.LinAlgError:
        ok = np.array([np.all(np.linalg.eigvalsh(m) > 0) for m in S3])
        raise _not_pd_error(name, S3, ~ok, offset) from None


def sandwich(J: np.ndarray, S: np.ndarray) -> np.ndarray:
    """``J S J^T`` for stacks ``J (N, m, n)`` and ``S (N, n, n)`` (or a shared ``(n, n)``), symmetric ``(N, m, m)``.

    Element-wise over the stack for small n (faster than stacked matmul of tiny matrices).
    """
    J = np.asarray(J, dtype=float)
    N, m, n = J.shape
    if n > _SMALL_N or m > _SMALL_N:
        C = J @ S @ np.swapaxes(J, -1, -2)
        return 0.5 * (C + np.swapaxes(C, -1, -2))
    Jc = np.ascontiguousarray(np.moveaxis(J, 0, -1))  # (m, n, N)
    shared = S.ndim == 2 or (S.ndim == 3 and S.strides[0] == 0)
    Sc = S.reshape(-1, n, n)[0] if shared else np.ascontiguousarray(np.moveaxis(S, 0, -1))
    T = [[sum(Jc[i, a] * Sc[a, b] for a in range(n)) for b in range(n)] for i in range(m)]
    C = np.empty((N, m, m))
    for i in range(m):
        for j in range(i, m):
            C[:, i, j] = C[:, j, i] = sum(T[i][b] * Jc[j, b] for b in range(n))
    return C


def broadcast_mean_cov(mean, cov, check_values: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Validate and broadcast a batch of Gaussians.

    Parameters
    ----------
    mean : array_like, shape (N, n) or (n,)
    cov : array_like, shape (N, n, n) or (n, n)
        A single ``(n, n)`` covariance is shared by all N means.
    check_values : bool
        Validate the covariance values here (shapes are always checked); a
        caller that validates chunk by chunk with :func:`checked_cholesky_cm`
        passes False.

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
    c = np.asarray(cov, dtype=float)
    if c.ndim == 2:
        c = np.broadcast_to(check_covariance("cov", c, n), (m.shape[0], n, n))
    else:
        if c.ndim != 3 or c.shape[1:] != (n, n):
            raise ValueError(f"cov must have shape (N, {n}, {n}) or ({n}, {n}), got {c.shape}")
        if c.shape[0] != m.shape[0]:
            raise ValueError(f"cov has {c.shape[0]} matrices but mean has {m.shape[0]} rows")
        if check_values:
            check_covariance("cov", c, n)
    return m, c
