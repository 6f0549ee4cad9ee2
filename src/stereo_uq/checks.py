"""Input validators shared by the library.

Every validator raises :class:`ValueError` whose message names the offending
argument and value; none of them prints or silently repairs its input.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "batched_cholesky",
    "sandwich_factor_cm",
    "checked_cholesky_cm",
    "coordinate_major",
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


#: Matrices per block of :func:`coordinate_major`'s transposing copy (a block's rows stay in L1).
_TRANSPOSE_BLOCK = 1024


def coordinate_major(c3: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Contiguous coordinate-major copy ``(n, n, M)`` of ``(M, n, n)`` matrices.

    A plain copy when ``c3`` is already stored coordinate-major (a view like
    ``np.moveaxis(cm, -1, 0)``, as :func:`stereo_uq.scenes.pixel_covariance`
    returns, or a slice of one); otherwise a block-by-block transposing copy,
    faster than numpy's single strided copy (same result). ``out``: a
    contiguous ``(n, n, M)`` array to copy into.
    """
    M, n, _ = c3.shape
    if out is None:
        out = np.empty((n, n, M))
    elif out.shape != (n, n, M) or not out.flags.c_contiguous:
        raise ValueError(f"out must be a contiguous array of shape {(n, n, M)}, got {out.shape}")
    cm = np.moveaxis(c3, 0, -1)
    if cm.strides[-1] == cm.itemsize or M <= 1:  # every entry already contiguous over matrices
        np.copyto(out, cm)
        return out
    flat, out2 = c3.reshape(M, n * n), out.reshape(n * n, M)
    for s in range(0, M, _TRANSPOSE_BLOCK):
        out2[:, s:s + _TRANSPOSE_BLOCK] = flat[s:s + _TRANSPOSE_BLOCK].T
    return out


def _exactly_symmetric(cm: np.ndarray) -> bool:
    n, _, M = cm.shape
    same = np.empty(M, dtype=bool)
    for i in range(n):
        for j in range(i + 1, n):
            if not np.equal(cm[i, j], cm[j, i], out=same).all():
                return False
    return True


def _check_symmetric_cm(cm, name, rtol, offset):
    n = cm.shape[0]
    for i in range(n):
        for j in range(i + 1, n):
            bad = ~(np.abs(cm[i, j] - cm[j, i]) <= rtol * np.sqrt(np.abs(cm[i, i] * cm[j, j])))
            if bad.any():
                k = int(np.argmax(bad))
                raise ValueError(f"{name}[{offset + k}] is not symmetric (|C[{i},{j}] - C[{j},{i}]| = "
                                 f"{abs(cm[i, j, k] - cm[j, i, k]):.3g})")


def checked_cholesky_cm(c3: np.ndarray, name: str = "cov", rtol: float = 1e-10, offset: int = 0,
                        out: np.ndarray | None = None) -> np.ndarray:
    """Validate ``(M, n, n)`` covariances (finite, symmetric, positive definite) and return their
    lower Cholesky factors coordinate-major, ``(n, n, M)`` (in ``out`` if given); messages name
    ``name[offset + k]``.

    Symmetry means ``|C_ij - C_ji| <= rtol sqrt(|C_ii C_jj|)``. The common case (exactly
    symmetric, positive definite) costs one coordinate-major copy (:func:`coordinate_major`),
    one equality test per pair of off-diagonal entries and the factorisation, done in that
    copy; any failure is diagnosed afterwards, in the order non-finite, not symmetric (beyond
    rtol), not positive definite.
    """
    cm = coordinate_major(c3, out)
    symmetric = _exactly_symmetric(cm)
    if symmetric and (bad := _cholesky_in_place(cm)) is None:
        return cm
    # NaN or inf anywhere fails a pivot (lower triangle) or the equality test (upper triangle)
    _require_finite(c3, name, offset)
    if not symmetric:  # cm is still the unfactorised copy
        _check_symmetric_cm(cm, name, rtol, offset)
        if (bad := _cholesky_in_place(cm)) is None:
            return cm
    raise _not_pd_error(name, c3, bad, offset)


def _not_pd_error(name: str, S3: np.ndarray, bad: np.ndarray, offset: int = 0) -> ValueError:
    i = int(np.argmax(bad))
    eig_min = np.linalg.eigvalsh(S3[i])[0]
    return ValueError(f"{name}[{offset + i}] is not positive definite (smallest eigenvalue {eig_min:.3g})")


def cholesky_coordinate_major(S3: np.ndarray, name: str = "cov", offset: int = 0) -> np.ndarray:
    """Lower Cholesky factors of ``(M, n, n)`` matrices, returned coordinate-major ``(n, n, M)``.

    Element-wise Cholesky-Banachiewicz over all M matrices at once (each entry
    is one contiguous length-M array), much faster than a per-matrix LAPACK
    call for small n. Only the lower triangle is read. Raises ``ValueError``
    naming the first matrix with a non-finite entry or a non-positive pivot
    (not strictly positive definite).
    """
    cm = coordinate_major(S3)
    bad = _cholesky_in_place(cm)
    if bad is None:
        return cm
    _require_finite(S3, name, offset)
    raise _not_pd_error(name, S3, bad, offset)


def _cholesky_in_place(Sc: np.ndarray) -> np.ndarray | None:
    """Element-wise Cholesky: overwrite coordinate-major ``Sc (n, n, M)`` with its lower factor
    (upper triangle set to 0) and return None; or, at the first pivot that is not finite and > 0
    in some matrix, stop and return that pivot's mask of failing matrices (``Sc`` is then partly
    overwritten). A NaN or inf in the lower triangle always reaches a pivot."""
    n, _, M = Sc.shape
    tmp = np.empty(M)
    for i in range(n):
        for j in range(i + 1):
            acc = Sc[i, j]  # L[i, j] replaces S[i, j], which is read only here
            for k in range(j):
                np.multiply(Sc[i, k], Sc[j, k], out=tmp)
                acc -= tmp
            if i == j:
                if not (acc.min(initial=np.inf) > 0 and acc.max(initial=-np.inf) < np.inf):
                    return ~((acc > 0) & (acc < np.inf))
                np.sqrt(acc, out=acc)
            else:
                acc /= Sc[j, j]
        Sc[i, i + 1:] = 0.0
    return None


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


def sandwich_factor_cm(J: np.ndarray, L: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """``J S J^T = (J L)(J L)^T``, coordinate-major ``(m, m, N)``, for Jacobians ``J (N, m, n)`` and
    lower Cholesky factors of ``S`` stored coordinate-major, ``L (n, n, N)`` or ``(n, n, 1)`` for a
    shared covariance (as returned by :func:`checked_cholesky_cm`).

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
