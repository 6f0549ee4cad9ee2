"""Pixel noise models: the covariance of the measured pixels ``(uL, vL, uR, vR)``.

Layer: geometry and noise (see the package docstring). Everything that says how the
measured pixels scatter about the true ones lives here; the scene builder
(:mod:`stereo_uq.scenes`) only calls it.
"""

from __future__ import annotations

import numpy as np

__all__ = ["pixel_covariance"]


def pixel_covariance(sigma_px, corr_u=0.0, corr_v=0.0) -> np.ndarray:
    """Covariance of ``(uL, vL, uR, vR)``, shape ``(N, 4, 4)`` (pixels^2).

    Equal standard deviation ``sigma_px`` on each coordinate, correlation
    ``corr_u`` between uL and uR and ``corr_v`` between vL and vR (e.g. from a
    matcher), none otherwise.

    Like the rig's outputs, the array is stored coordinate-major (``C[:, i, j]``
    contiguous over points), the layout the batched propagators work in.
    """
    s = np.atleast_1d(np.asarray(sigma_px, dtype=float))
    cu = np.broadcast_to(np.asarray(corr_u, dtype=float), s.shape)
    cv = np.broadcast_to(np.asarray(corr_v, dtype=float), s.shape)
    if np.any(~(s > 0)):
        raise ValueError(f"sigma_px must be > 0, got {s[~(s > 0)][0]!r}")
    if np.any(np.abs(cu) >= 1) or np.any(np.abs(cv) >= 1):
        raise ValueError("pixel noise correlations must lie in (-1, 1)")
    C = np.zeros((4, 4) + s.shape)
    for i in range(4):
        C[i, i] = s * s
    C[0, 2] = C[2, 0] = cu * s * s
    C[1, 3] = C[3, 1] = cv * s * s
    return np.moveaxis(C, (0, 1), (-2, -1))
