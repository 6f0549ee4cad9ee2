"""Measurement models: how a true 3D point becomes pixels and pixels become a point.

A :class:`Model` bundles ``project`` (true point -> clean measured pixels),
``triangulate`` (pixels -> point, NaN where no point exists), ``jacobian`` and
``hessian`` of ``triangulate``. Geometries:

``rectified``
    :class:`~stereo_uq.geometry.rectified.RectifiedStereo`, all derivatives analytic.
``distorted``
    The rectified rig seen through Brown-Conrady lenses: pixels are measured
    (and noisy) in distorted coordinates, undistorted, then triangulated.
``verged_dlt`` / ``verged_midpoint``
    A toed-in pair (:meth:`~stereo_uq.geometry.twoview.TwoViewRig.verged`) triangulated
    by linear DLT or by the midpoint method.
``verged_rectified``
    The same toed-in pair rectified first (Fusiello et al. 2000), then
    triangulated with the rectified formulas.

Numerical derivatives (central differences) are used where analytic ones are
not implemented; they are tested against the analytic rectified ones.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np

from stereo_uq.core.numdiff import central_jacobian
from stereo_uq.geometry.camera import PinholeCamera
from stereo_uq.geometry.estimand import check_d_min, to_inverse_depth
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.geometry.twoview import TwoViewRig, rectify

__all__ = ["Model", "build_model", "GEOMETRIES", "DEFAULT_GEOMETRY", "numerical_hessian"]

GEOMETRIES = ("rectified", "distorted", "verged_dlt", "verged_midpoint", "verged_rectified")
#: A scenario's geometry when its config names none (the schema's default of ``scenarios.*.geometry``).
DEFAULT_GEOMETRY = "rectified"


def numerical_hessian(jacobian: Callable, x) -> np.ndarray:
    """Central differences of a Jacobian ``(..., n) -> (..., m, n)``, giving ``(..., m, n, n)``."""
    x = np.asarray(x, dtype=float)

    def flat(z):
        J = np.asarray(jacobian(z))
        return J.reshape(J.shape[:-2] + (-1,))

    H = central_jacobian(flat, x)  # (..., m*n, n)
    n = x.shape[-1]
    H = H.reshape(x.shape[:-1] + (-1, n, n))
    return 0.5 * (H + np.swapaxes(H, -1, -2))


@dataclass(frozen=True)
class Model:
    """A measurement model (see module docstring).

    Attributes
    ----------
    geometry : str
    project : callable, ``(N, 3) -> (N, 4)``
        True points (metres, rig frame) to clean measured pixels.
    triangulate : callable, ``(..., 4) -> (..., 3)``
    jacobian : callable, ``(..., 4) -> (..., 3, 4)``
    hessian : callable, ``(..., 4) -> (..., 3, 4, 4)``
    rectified : RectifiedStereo
        The rectified pair the model reduces to (for d / sigma_d).
    rectify_pixels : callable, ``(..., 4) -> (..., 4)``
        Measured pixels to the rectified pair's ideal pixels.
    inverse_depth : callable, ``(..., 4) -> (..., 3)``
        Pixels to ``(X/Z, Y/Z, 1/Z)``: linear for ``rectified``
        (:meth:`~stereo_uq.geometry.rectified.RectifiedStereo.inverse_depth`), through
        ``triangulate`` otherwise.
    inverse_depth_jacobian : callable, ``(..., 4) -> (..., 3, 4)``
    """

    geometry: str
    project: Callable
    triangulate: Callable
    jacobian: Callable
    hessian: Callable
    rectified: RectifiedStereo
    rectify_pixels: Callable
    inverse_depth: Callable
    inverse_depth_jacobian: Callable

    def derivative(self, name: str) -> Callable:
        return {"jacobian": self.jacobian, "hessian": self.hessian}[name]

    def conditioned(self, d_min_px: float) -> Callable:
        """``triangulate`` on the declared estimand: NaN rows where the rectified disparity is ``<= d_min_px``
        (:mod:`stereo_uq.geometry.estimand`). The Monte Carlo rejects those rows and counts them."""
        d_min = check_d_min(d_min_px, "d_min_px")
        if self.geometry == "rectified":
            return partial(self.rectified.triangulate, min_disparity_px=d_min)
        tri, rect = self.triangulate, self.rectify_pixels

        def conditioned_triangulate(pixels):
            y = np.array(tri(pixels), dtype=float)
            r = rect(pixels)
            y[~(r[..., 0] - r[..., 2] > d_min)] = np.nan
            return y

        return conditioned_triangulate


class _Distorted:
    """Rectified rig behind identical distorting lenses."""

    def __init__(self, stereo: RectifiedStereo, dist):
        self.stereo = stereo
        self.cam = PinholeCamera(stereo.focal_px, stereo.focal_px, stereo.cx, stereo.cy, dist=tuple(dist))

    def _ideal(self, pixels):
        """Measured (distorted) pixels -> the ideal pixels of the rectified pair, ``(..., 4)``."""
        p = np.asarray(pixels, dtype=float)
        out = np.empty_like(p)
        for sl in (slice(0, 2), slice(2, 4)):
            out[..., sl] = self.cam.normalised_to_pixels(self.cam.undistort_pixels(p[..., sl]))
        return out

    def project(self, points):
        ideal = self.stereo.project(points)
        out = np.empty_like(ideal)
        for sl in (slice(0, 2), slice(2, 4)):
            out[..., sl] = self.cam.distort_pixels(ideal[..., sl])
        return out

    def triangulate(self, pixels):
        return self.stereo.triangulate(self._ideal(pixels))


def _inverse_depth_of(triangulate: Callable) -> tuple[Callable, Callable]:
    """Inverse depth through a triangulation (not exactly linear in the pixels) and its central-difference Jacobian."""
    inv = lambda p: to_inverse_depth(triangulate(p))  # noqa: E731
    return inv, lambda p: central_jacobian(inv, p)


def build_model(geometry: str, focal_px: float, baseline_m: float, cx: float, cy: float,
                dist=(0.0, 0.0, 0.0, 0.0, 0.0), vergence_deg: float = 0.0) -> Model:
    """Build the measurement model of one rig.

    Parameters
    ----------
    geometry : str
        One of :data:`GEOMETRIES`.
    focal_px, baseline_m, cx, cy : float
        Intrinsics (pixels) and baseline (metres).
    dist : sequence of float
        ``(k1, k2, p1, p2, k3)``; used by ``distorted`` and the verged geometries.
    vergence_deg : float
        Total toe-in angle of the verged geometries, degrees.
    """
    stereo = RectifiedStereo(focal_px, baseline_m, cx, cy)
    ident = lambda p: np.asarray(p, dtype=float)  # noqa: E731
    if geometry == "rectified":
        return Model(geometry, stereo.project, stereo.triangulate, stereo.jacobian, stereo.hessian, stereo, ident,
                     stereo.inverse_depth, stereo.inverse_depth_jacobian)
    if geometry == "distorted":
        m = _Distorted(stereo, dist)
        jac = lambda p: central_jacobian(m.triangulate, p)  # noqa: E731
        return Model(geometry, m.project, m.triangulate, jac, lambda p: numerical_hessian(jac, p), stereo, m._ideal,
                     *_inverse_depth_of(m.triangulate))
    if geometry in ("verged_dlt", "verged_midpoint", "verged_rectified"):
        cam = PinholeCamera(focal_px, focal_px, cx, cy, dist=tuple(dist))
        rig = TwoViewRig.verged(cam, baseline_m, vergence_deg)
        rect = rectify(rig)
        tri = {
            "verged_dlt": rig.triangulate_dlt,
            "verged_midpoint": rig.triangulate_midpoint,
            "verged_rectified": rect.triangulate,
        }[geometry]
        jac = lambda p: central_jacobian(tri, p)  # noqa: E731
        return Model(geometry, rig.project, tri, jac, lambda p: numerical_hessian(jac, p), rect.stereo, rect.rectify_pixels,
                     *_inverse_depth_of(tri))
    raise ValueError(f"geometry must be one of {GEOMETRIES}, got {geometry!r}")
