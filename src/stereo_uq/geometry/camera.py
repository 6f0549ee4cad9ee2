"""Pinhole camera with Brown-Conrady distortion.

Conventions (OpenCV): camera frame x right, y down, z forward; pixel
coordinates (u, v) with u along image rows to the right and v down. The
intrinsic matrix is ``K = [[fx, skew, cx], [0, fy, cy], [0, 0, 1]]``.
Distortion coefficients are ``(k1, k2, p1, p2, k3)`` in OpenCV order and act on
normalised coordinates ``(x, y) = (X/Z, Y/Z)``::

    r2 = x^2 + y^2
    radial = 1 + k1 r2 + k2 r2^2 + k3 r2^3
    xd = x radial + 2 p1 x y + p2 (r2 + 2 x^2)
    yd = y radial + p1 (r2 + 2 y^2) + 2 p2 x y

References: Brown (1966), "Decentering distortion of lenses"; OpenCV
``calib3d`` documentation (``projectPoints``, ``undistortPoints``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from stereo_uq.core.checks import check_positive

__all__ = ["PinholeCamera", "distort", "distortion_jacobian", "undistort"]

#: Convergence tolerance of :func:`undistort` in normalised coordinates.
UNDISTORT_TOL = 1e-13
UNDISTORT_MAX_ITER = 50


def _coeffs(dist) -> np.ndarray:
    d = np.zeros(5)
    if dist is not None:
        dist = np.asarray(dist, dtype=float).ravel()
        if dist.size > 5:
            raise ValueError(f"distortion must have at most 5 coefficients (k1,k2,p1,p2,k3), got {dist.size}")
        if not np.all(np.isfinite(dist)):
            raise ValueError(f"distortion coefficients must be finite, got {dist}")
        d[: dist.size] = dist
    return d


def distort(xy, dist) -> np.ndarray:
    """Apply Brown-Conrady distortion to normalised coordinates.

    Parameters
    ----------
    xy : array_like, shape (..., 2)
        Undistorted normalised coordinates.
    dist : array_like, shape (<=5,)
        ``(k1, k2, p1, p2, k3)``; missing trailing coefficients are zero.

    Returns
    -------
    ndarray, shape (..., 2)
        Distorted normalised coordinates.
    """
    k1, k2, p1, p2, k3 = _coeffs(dist)
    xy = np.asarray(xy, dtype=float)
    x, y = xy[..., 0], xy[..., 1]
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2 * p1 * x * y + p2 * (r2 + 2 * x * x)
    yd = y * radial + p1 * (r2 + 2 * y * y) + 2 * p2 * x * y
    return np.stack([xd, yd], axis=-1)


def distortion_jacobian(xy, dist) -> np.ndarray:
    """Analytic Jacobian of :func:`distort`, shape ``(..., 2, 2)`` (d(xd, yd) / d(x, y))."""
    k1, k2, p1, p2, k3 = _coeffs(dist)
    xy = np.asarray(xy, dtype=float)
    x, y = xy[..., 0], xy[..., 1]
    r2 = x * x + y * y
    radial = 1 + r2 * (k1 + r2 * (k2 + r2 * k3))
    dradial_dr2 = k1 + r2 * (2 * k2 + 3 * k3 * r2)
    J = np.empty(xy.shape[:-1] + (2, 2))
    J[..., 0, 0] = radial + 2 * x * x * dradial_dr2 + 2 * p1 * y + 6 * p2 * x
    J[..., 0, 1] = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y
    J[..., 1, 0] = 2 * x * y * dradial_dr2 + 2 * p1 * x + 2 * p2 * y
    J[..., 1, 1] = radial + 2 * y * y * dradial_dr2 + 6 * p1 * y + 2 * p2 * x
    return J


def undistort(xy_distorted, dist, *, tol: float = UNDISTORT_TOL, max_iter: int = UNDISTORT_MAX_ITER) -> np.ndarray:
    """Invert :func:`distort` by vectorised Newton iterations.

    Starts from the distorted coordinates and iterates
    ``xy <- xy - J(xy)^-1 (distort(xy) - xy_distorted)`` until the residual is
    below ``tol`` (normalised units; 1e-13 is about 1e-10 px for f ~ 1000 px).

    Raises
    ------
    ValueError
        If some point does not converge within ``max_iter`` iterations (the
        distortion model is not invertible there).
    """
    target = np.asarray(xy_distorted, dtype=float)
    d = _coeffs(dist)
    if not d.any():
        return target.copy()
    xy = target.copy()
    for _ in range(max_iter):
        res = distort(xy, d) - target
        if np.all(np.abs(res) < tol):
            return xy
        J = distortion_jacobian(xy, d)
        xy = xy - np.linalg.solve(J, res[..., None])[..., 0]
    res = distort(xy, d) - target
    if not np.all(np.abs(res) < tol):
        worst = np.unravel_index(np.argmax(np.abs(res)), res.shape)
        raise ValueError(
            f"undistort did not converge within {max_iter} iterations "
            f"(residual {np.abs(res).max():.3g} at index {worst[:-1]}); distortion not invertible there"
        )
    return xy


@dataclass(frozen=True)
class PinholeCamera:
    """A pinhole camera with intrinsics and Brown-Conrady distortion.

    Parameters
    ----------
    fx, fy : float
        Focal lengths in pixels (> 0).
    cx, cy : float
        Principal point in pixels.
    skew : float
        ``K[0, 1]`` in pixels (0 for all practical cameras).
    dist : tuple of float
        ``(k1, k2, p1, p2, k3)``, OpenCV order; zeros mean no distortion.
    """

    fx: float
    fy: float
    cx: float
    cy: float
    skew: float = 0.0
    dist: tuple = field(default=(0.0, 0.0, 0.0, 0.0, 0.0))

    def __post_init__(self):
        check_positive("fx", self.fx)
        check_positive("fy", self.fy)
        object.__setattr__(self, "dist", tuple(float(v) for v in _coeffs(self.dist)))

    @property
    def K(self) -> np.ndarray:
        """Intrinsic matrix, shape (3, 3)."""
        return np.array([[self.fx, self.skew, self.cx], [0.0, self.fy, self.cy], [0.0, 0.0, 1.0]])

    def normalised_to_pixels(self, xy) -> np.ndarray:
        """Map (already distorted) normalised coordinates ``(..., 2)`` to pixels ``(..., 2)``."""
        xy = np.asarray(xy, dtype=float)
        u = self.fx * xy[..., 0] + self.skew * xy[..., 1] + self.cx
        v = self.fy * xy[..., 1] + self.cy
        return np.stack([u, v], axis=-1)

    def pixels_to_normalised(self, pixels) -> np.ndarray:
        """Inverse of :meth:`normalised_to_pixels` (no undistortion), ``(..., 2) -> (..., 2)``."""
        p = np.asarray(pixels, dtype=float)
        y = (p[..., 1] - self.cy) / self.fy
        x = (p[..., 0] - self.cx - self.skew * y) / self.fx
        return np.stack([x, y], axis=-1)

    def undistort_pixels(self, pixels) -> np.ndarray:
        """Distorted pixels ``(..., 2)`` -> undistorted normalised coordinates ``(..., 2)``."""
        return undistort(self.pixels_to_normalised(pixels), self.dist)

    def distort_pixels(self, pixels_ideal) -> np.ndarray:
        """Ideal (undistorted) pixels ``(..., 2)`` -> distorted pixels ``(..., 2)``."""
        return self.normalised_to_pixels(distort(self.pixels_to_normalised(pixels_ideal), self.dist))

    def project(self, points_cam, *, jacobian: bool = False):
        """Project camera-frame points to (distorted) pixels.

        Parameters
        ----------
        points_cam : array_like, shape (N, 3)
            Points in this camera's frame, metres, Z > 0.
        jacobian : bool
            Also return d(u, v)/d(X, Y, Z), shape (N, 2, 3), analytic.

        Returns
        -------
        pixels : ndarray, shape (N, 2)
        J : ndarray, shape (N, 2, 3), only if ``jacobian``.
        """
        P = np.asarray(points_cam, dtype=float)
        if P.shape[-1] != 3:
            raise ValueError(f"points_cam must have shape (N, 3), got {P.shape}")
        Z = P[..., 2]
        if np.any(~(Z > 0)):
            raise ValueError("points_cam must have Z > 0 (in front of the camera)")
        xy = P[..., :2] / Z[..., None]
        pix = self.normalised_to_pixels(distort(xy, self.dist))
        if not jacobian:
            return pix
        # d(xy)/dP
        dxy = np.zeros(P.shape[:-1] + (2, 3))
        dxy[..., 0, 0] = 1 / Z
        dxy[..., 1, 1] = 1 / Z
        dxy[..., 0, 2] = -xy[..., 0] / Z
        dxy[..., 1, 2] = -xy[..., 1] / Z
        Kp = np.array([[self.fx, self.skew], [0.0, self.fy]])
        J = Kp @ distortion_jacobian(xy, self.dist) @ dxy
        return pix, J
