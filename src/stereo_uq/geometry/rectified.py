"""Rectified stereo pair: projection, triangulation and its analytic derivatives.

Conventions (OpenCV): x right, y down, z forward. The left camera is at the
origin, the right camera centre is at ``(+b, 0, 0)``; both look along +Z with
identical intrinsics (square pixels, focal length ``f`` in pixels, principal
point ``(cx, cy)``). A pixel measurement vector is ``x = (uL, vL, uR, vR)``
and the disparity ``d = uL - uR`` is positive for points in front.

Triangulation (Hartley & Zisserman, sec. 12; Sibley et al. 2005)::

    Z = f b / d
    X = (uL - cx) b / d
    Y = (v_bar - cy) b / d,   v_bar = (vL + vR) / 2

``v_bar`` is the least-squares vertical coordinate: for a rectified pair both
rows predict ``v = f Y / Z + cy``, and with equal, independent noise on vL and
vR the ``Y`` minimising ``(vL - v)^2 + (vR - v)^2`` at fixed depth is the one
that uses their mean. ``X`` is referred to the left camera, as in KITTI.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereo_uq.core.checks import check_positive

__all__ = ["RectifiedStereo"]


@dataclass(frozen=True)
class RectifiedStereo:
    """A rectified stereo rig.

    Parameters
    ----------
    focal_px : float
        Focal length in pixels (> 0), shared by both cameras.
    baseline_m : float
        Distance between the camera centres in metres (> 0).
    cx, cy : float
        Principal point in pixels, shared by both cameras.
    """

    focal_px: float
    baseline_m: float
    cx: float = 0.0
    cy: float = 0.0

    def __post_init__(self):
        check_positive("focal_px", self.focal_px)
        check_positive("baseline_m", self.baseline_m)
        for name in ("cx", "cy"):
            if not np.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)!r}")

    # ------------------------------------------------------------------ geometry
    def project(self, points) -> np.ndarray:
        """Project points in the left-camera frame to pixels.

        Parameters
        ----------
        points : array_like, shape (..., 3)
            ``(X, Y, Z)`` in metres with ``Z > 0``.

        Returns
        -------
        ndarray, shape (..., 4)
            ``(uL, vL, uR, vR)`` in pixels; ``vR == vL``.
        """
        P = np.asarray(points, dtype=float)
        if P.shape[-1] != 3:
            raise ValueError(f"points must have shape (..., 3), got {P.shape}")
        if np.any(~(P[..., 2] > 0)):
            raise ValueError("points must have Z > 0 (in front of both cameras)")
        f, b = self.focal_px, self.baseline_m
        inv_z = 1.0 / P[..., 2]
        uL = f * P[..., 0] * inv_z + self.cx
        v = f * P[..., 1] * inv_z + self.cy
        uR = f * (P[..., 0] - b) * inv_z + self.cx
        return np.stack([uL, v, uR, v], axis=-1)

    def disparity(self, pixels) -> np.ndarray:
        """``d = uL - uR`` in pixels, shape ``(...)`` from pixels ``(..., 4)``."""
        p = np.asarray(pixels, dtype=float)
        return p[..., 0] - p[..., 2]

    def triangulate(self, pixels, min_disparity_px: float = 0.0) -> np.ndarray:
        """Triangulate pixel measurements.

        Parameters
        ----------
        pixels : array_like, shape (..., 4)
            ``(uL, vL, uR, vR)`` in pixels.
        min_disparity_px : float
            Rows with ``d <= min_disparity_px`` are NaN (default 0: no point in
            front of both cameras). The Monte Carlo passes the declared
            estimand's ``d_min`` here (:mod:`stereo_uq.geometry.estimand`).

        Returns
        -------
        ndarray, shape (..., 3)
            ``(X, Y, Z)`` in metres, left-camera frame; NaN rows where
            ``d <= min_disparity_px``.
        """
        p = np.asarray(pixels, dtype=float)
        if p.shape[-1] != 4:
            raise ValueError(f"pixels must have shape (..., 4), got {p.shape}")
        uL, vL, uR, vR = p.transpose((p.ndim - 1,) + tuple(range(p.ndim - 1)))  # views, no copy
        d_min = max(float(min_disparity_px), 0.0)
        # coordinate-major storage: out[..., j] is contiguous, which keeps
        # Monte Carlo reductions over samples contiguous (see montecarlo.py).
        # s = b / d is built in the Z row, so the call allocates nothing else.
        out = np.empty((3,) + p.shape[:-1])
        s = out[2, ...]
        np.subtract(uL, uR, out=s)  # disparity
        if s.min(initial=np.inf) > d_min:
            np.divide(self.baseline_m, s, out=s)
        else:
            d = s.copy()
            s[...] = np.nan
            np.divide(self.baseline_m, d, out=s, where=d > d_min)
        np.subtract(uL, self.cx, out=out[0, ...])
        out[0, ...] *= s
        # Y = (vL + vR - 2 cy) s / 2: bit-identical to ((vL + vR) / 2 - cy) s (powers of two are exact)
        np.add(vL, vR, out=out[1, ...])
        out[1, ...] -= 2.0 * self.cy
        out[1, ...] *= s
        out[1, ...] *= 0.5
        s *= self.focal_px  # Z = f b / d, last: the other rows needed s
        return out.transpose(tuple(range(1, out.ndim)) + (0,))  # (..., 3), a view (np.moveaxis costs 2 us)

    __call__ = triangulate

    def inverse_depth(self, pixels) -> np.ndarray:
        """Inverse-depth coordinates ``(alpha, beta, rho) = (X/Z, Y/Z, 1/Z)`` of pixel measurements.

        For a rectified pair they are *linear* in the pixels,
        ``alpha = (uL - cx) / f``, ``beta = (v_bar - cy) / f``, ``rho = d / (f b)``
        (Civera et al. 2008 use the same parametrisation for monocular SLAM), so a
        Gaussian in the pixels gives an exactly Gaussian ``(alpha, beta, rho)``;
        defined for every disparity, also ``d <= 0`` (a point at or beyond infinity).

        Parameters
        ----------
        pixels : array_like, shape (..., 4)

        Returns
        -------
        ndarray, shape (..., 3)
            ``alpha``, ``beta`` (dimensionless) and ``rho`` (1/m).
        """
        p = np.asarray(pixels, dtype=float)
        if p.shape[-1] != 4:
            raise ValueError(f"pixels must have shape (..., 4), got {p.shape}")
        return p @ self.inverse_depth_matrix().T - np.array([self.cx, self.cy, 0.0]) / self.focal_px

    def inverse_depth_matrix(self) -> np.ndarray:
        """The constant ``(3, 4)`` Jacobian of :meth:`inverse_depth`."""
        f, b = self.focal_px, self.baseline_m
        return np.array([[1 / f, 0, 0, 0], [0, 0.5 / f, 0, 0.5 / f], [1 / (f * b), 0, -1 / (f * b), 0]])

    def inverse_depth_jacobian(self, pixels) -> np.ndarray:
        """Jacobian of :meth:`inverse_depth`, shape ``(..., 3, 4)`` (the same at every point)."""
        p = np.asarray(pixels, dtype=float)
        return np.broadcast_to(self.inverse_depth_matrix(), p.shape[:-1] + (3, 4)).copy()

    # ----------------------------------------------------------- derivatives
    @staticmethod
    def _differentiable(pixels):
        """``(pixels as float (..., 4), disparity (...))``; ``ValueError`` unless every d > 0."""
        p = np.asarray(pixels, dtype=float)
        if p.shape[-1] != 4:
            raise ValueError(f"pixels must have shape (..., 4), got {p.shape}")
        d = np.asarray(p[..., 0] - p[..., 2])
        if not d.min(initial=np.inf) > 0:
            raise ValueError("derivatives need disparity uL - uR > 0 at every point")
        return p, d

    def _parts(self, pixels):
        p, d = self._differentiable(pixels)
        g = 1.0 / d
        # each output is b * a(x) * g(x) with a linear in x (Z: a = f, constant)
        a = np.stack(
            [p[..., 0] - self.cx, 0.5 * (p[..., 1] + p[..., 3]) - self.cy, np.full(d.shape, self.focal_px)],
            axis=-1,
        )
        grad_a = np.array([[1.0, 0, 0, 0], [0, 0.5, 0, 0.5], [0, 0, 0, 0]])  # (3, 4)
        grad_g = np.zeros(p.shape[:-1] + (4,))
        grad_g[..., 0] = -g * g
        grad_g[..., 2] = g * g
        return a, g, grad_a, grad_g

    def jacobian(self, pixels) -> np.ndarray:
        """Analytic Jacobian d(X, Y, Z)/d(uL, vL, uR, vR).

        Parameters
        ----------
        pixels : array_like, shape (..., 4)

        Returns
        -------
        ndarray, shape (..., 3, 4)
        """
        p, d = self._differentiable(pixels)
        uL, vL, uR, vR = (p[..., j] for j in range(4))
        # each output is b a(x) / d with a = (uL - cx, (vL + vR) / 2 - cy, f), so
        # dy/dx = b grad(a) / d - b a grad(d) / d^2 and grad(d) = (1, 0, -1, 0)
        J = np.zeros((3, 4) + d.shape)  # coordinate-major: J[i, j] is contiguous over points
        bg = np.divide(self.baseline_m, d, out=J[1, 1])  # b / d
        bg2 = np.divide(bg, d, out=d)  # b / d^2
        np.subtract(uL, self.cx, out=J[0, 2])
        J[0, 2] *= bg2  # b a_x / d^2
        np.subtract(self.cx, uR, out=J[0, 0])
        J[0, 0] *= bg2  # b / d - b a_x / d^2 = b (cx - uR) / d^2, without the cancellation
        np.add(vL, vR, out=J[1, 2])
        J[1, 2] -= 2.0 * self.cy
        J[1, 2] *= 0.5
        J[1, 2] *= bg2  # b a_y / d^2
        np.negative(J[1, 2], out=J[1, 0])
        bg *= 0.5
        J[1, 3] = bg
        np.multiply(bg2, self.focal_px, out=J[2, 2])
        np.negative(J[2, 2], out=J[2, 0])
        return np.moveaxis(J, (0, 1), (-2, -1))

    def hessian(self, pixels) -> np.ndarray:
        """Analytic Hessians of (X, Y, Z) with respect to the pixels.

        Parameters
        ----------
        pixels : array_like, shape (..., 4)

        Returns
        -------
        ndarray, shape (..., 3, 4, 4)
            ``H[..., k, i, j] = d^2 y_k / dx_i dx_j``.
        """
        a, g, grad_a, grad_g = self._parts(pixels)
        b = self.baseline_m
        hg = np.zeros(g.shape + (4, 4))
        g3 = 2 * g**3
        hg[..., 0, 0] = g3
        hg[..., 2, 2] = g3
        hg[..., 0, 2] = -g3
        hg[..., 2, 0] = -g3
        cross = grad_a[:, :, None] * grad_g[..., None, None, :]  # (..., 3, 4, 4)
        return b * (a[..., :, None, None] * hg[..., None, :, :] + cross + np.swapaxes(cross, -1, -2))

    @staticmethod
    def sigma_disparity(cov_pixels) -> np.ndarray:
        """Standard deviation of ``d = uL - uR`` for pixel covariances ``(..., 4, 4)``."""
        c = np.asarray(cov_pixels, dtype=float)
        return np.sqrt(c[..., 0, 0] + c[..., 2, 2] - 2 * c[..., 0, 2])
