"""One-dimensional illustrations of propagation through Z = f b / d (chapter Figs. 3.1-3.2 redone).

The disparity is ``d ~ N(D, sigma_d^2)`` with ``D = f b / Z0`` and
``sigma_d = sqrt(2) sigma_px`` (independent noise on uL and uR). The exact
density of ``Z = f b / d`` restricted to ``d > 0`` is, by change of variables,
``p_Z(z) = N(f b / z; D, sigma_d^2) f b / z^2 / P(d > 0)``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from stereo_uq.core.distributions import norm_pdf, norm_sf
from stereo_uq.geometry.estimand import sigma_disparity_px
from stereo_uq.propagation.propagators import linearised, sigma_points, unscented

__all__ = ["depth_density", "DepthIllustration", "depth_illustration"]


def depth_density(z, fb: float, D: float, sigma_d: float) -> np.ndarray:
    """Exact density of ``Z = fb / d`` for ``d ~ N(D, sigma_d^2)`` truncated to ``d > 0``, at ``z > 0``."""
    z = np.asarray(z, dtype=float)
    p = norm_pdf(fb / z, D, sigma_d) * fb / z**2
    return p / norm_sf(0.0, D, sigma_d)


@dataclass
class DepthIllustration:
    fb: float
    D: float
    sd: float
    d_over_sigma_d: float
    d_grid: np.ndarray
    z_curve: np.ndarray
    tangent: np.ndarray
    z_grid: np.ndarray
    density: np.ndarray
    mean: float
    std: float
    sigma_d: np.ndarray
    sigma_z: np.ndarray

    def draw(self, axes, colour, label):
        """Left: the curve and p(d); right: exact p(Z) shaded and the Gaussian approximation."""
        ax0, ax1 = axes
        ax0.plot(self.d_grid, self.z_curve, "k", lw=1.2, label="$Z = fb/d$")
        ylo, yhi = 0.0, float(np.quantile(self.z_grid, 0.98))
        pd_ = norm_pdf(self.d_grid, self.D, self.sd)
        ax0.fill_between(self.d_grid, ylo, ylo + 0.25 * (yhi - ylo) * pd_ / pd_.max(), color="0.8", label="p(d)")
        ax0.set_ylim(ylo, yhi)
        ax0.set_xlabel("disparity d [px]")
        ax0.set_ylabel("depth Z [m]")
        ax1.fill_between(self.z_grid, 0, self.density, color="0.8", label="exact p(Z)")
        ax1.plot(self.z_grid, norm_pdf(self.z_grid, self.mean, self.std), color=colour, label=label)
        ax1.axvline(self.fb / self.D, color="k", lw=0.6, ls=":", label="true depth")
        ax1.set_xlabel("depth Z [m]")
        ax1.set_ylabel("density [1/m]")


def depth_illustration(focal_px, baseline_m, sigma_px, depth_m, method="linearised", alpha=1.0, beta=2.0,
                       kappa=0.0) -> DepthIllustration:
    """Curves and the Gaussian of ``method`` ("linearised" or "unscented") for the 1-D depth map."""
    fb = focal_px * baseline_m
    D = fb / depth_m
    sd = sigma_disparity_px(sigma_px)
    f = lambda d: fb / d  # noqa: E731
    lo = max(D - 3.5 * sd, 0.25 * D)
    d_grid = np.linspace(lo, D + 3.5 * sd, 400)
    mu, var = np.array([[D]]), np.array([[sd * sd]])
    if method == "linearised":
        m, C = linearised(lambda x: f(x), mu, var, jacobian=lambda x: (-fb / x**2)[..., None])
        sig_d = np.array([D])
    else:
        m, C = unscented(lambda x: f(x), mu, var, alpha, beta, kappa)
        sig_d = sigma_points(mu, var, alpha, kappa)[0, :, 0]
    z_hi = min(float(fb / lo), float(m[0, 0] + 5 * np.sqrt(C[0, 0, 0])))
    z_grid = np.linspace(max(fb / (D + 4.5 * sd), 1e-3), z_hi, 600)
    return DepthIllustration(fb, D, sd, D / sd, d_grid, f(d_grid), fb / D - fb / D**2 * (d_grid - D), z_grid,
                             depth_density(z_grid, fb, D, sd), float(m[0, 0]), float(np.sqrt(C[0, 0, 0])),
                             sig_d, f(sig_d))
