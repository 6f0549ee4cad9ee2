"""Vectorised numerical derivatives.

Used where an analytic Jacobian is not practical (DLT, midpoint, rectified
verged pairs, user functions passed to :func:`stereo_uq.propagation.propagators.linearised`).
"""

from __future__ import annotations

import numpy as np

__all__ = ["central_jacobian"]


def central_jacobian(func, x, *, rel_step: float | None = None) -> np.ndarray:
    """Central-difference Jacobian of a vectorised function.

    Parameters
    ----------
    func : callable
        Maps ``(..., n) -> (..., m)``; it is called once on an array of shape
        ``(..., 2n, n)`` holding all perturbed inputs.
    x : array_like, shape (..., n)
        Evaluation points.
    rel_step : float, optional
        Step relative to ``max(|x_j|, 1)``; default ``eps**(1/3)`` (about 6e-6),
        which balances truncation (O(h^2)) and rounding (O(eps/h)) error.

    Returns
    -------
    ndarray, shape (..., m, n)
    """
    x = np.asarray(x, dtype=float)
    n = x.shape[-1]
    if rel_step is None:
        rel_step = np.finfo(float).eps ** (1 / 3)
    h = rel_step * np.maximum(np.abs(x), 1.0)  # (..., n)
    eye = np.eye(n)
    step = h[..., None, :] * eye  # (..., n, n): row j perturbs coordinate j
    xs = np.concatenate([x[..., None, :] + step, x[..., None, :] - step], axis=-2)  # (..., 2n, n)
    ys = np.asarray(func(xs))
    diff = (ys[..., :n, :] - ys[..., n:, :]) / (2 * h[..., :, None])  # (..., n, m)
    return np.swapaxes(diff, -1, -2)
