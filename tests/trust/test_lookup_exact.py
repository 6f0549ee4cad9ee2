"""The lookup's intervals contain the exact crossings (issue 28, item 5): the Hellinger distance between a
method's Gaussian and the exact law of a rectified point, by deterministic quadrature, against the shipped
curves' thresholds and their intervals (Monte Carlo and interpolation error both).

The exact law is the image of (u', v, d) = ((uL + uR) / 2, (vL + vR) / 2, uL - uR), independent Gaussians for
uncorrelated pixel noise, truncated at d > d_min (the estimand); with y = (X, Y, Z) = ((u' - cx) b / d + b / 2,
(v - cy) b / d, f b / d) and |det dy/ds| = f b^3 / d^4,

    H^2 = 1 - E[ sqrt(q(y(s)) |det dy/ds| / p(s)) | d > d_min ],

an expectation under a Gaussian: Gauss-Hermite nodes in u' and v, Gauss-Legendre in d.
"""

import numpy as np
import pytest
from scipy import optimize, special

from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, depth_at_ratio, sigma_disparity_px
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.methods import method_call
from stereo_uq.geometry.models import build_model
from stereo_uq.trust.curves import curve_rig, lookup_thresholds, shipped_curves

RIG = curve_rig()


def exact_hellinger(method: str, ratio: float, n_uv: int = 24, n_d: int = 240) -> float:
    f, b, sigma = RIG["focal_px"], RIG["baseline_m"], RIG["sigma_px"]
    st = RectifiedStereo(f, b, 0.0, 0.0)
    z = depth_at_ratio(f, b, ratio, sigma_disparity_px(sigma))
    px = st.project(np.array([[0.0, 0.0, z]]))
    cov = pixel_covariance(np.array([sigma]))
    model = build_model("rectified", f, b, 0.0, 0.0)
    fn, func, kw, _ = method_call(model, method)
    m, C = fn(func, px, cov, **kw)
    m, Ci = m[0], np.linalg.inv(C[0])
    logdet_c = np.linalg.slogdet(C[0])[1]
    # s = (u', v, d): means and standard deviations of independent Gaussians
    mu_u, mu_v, mu_d = 0.5 * (px[0, 0] + px[0, 2]), 0.5 * (px[0, 1] + px[0, 3]), px[0, 0] - px[0, 2]
    s_uv, s_d = sigma / np.sqrt(2), sigma * np.sqrt(2)
    t, w = np.polynomial.hermite_e.hermegauss(n_uv)  # nodes for N(0, 1), weights sum to sqrt(2 pi)
    w = w / np.sqrt(2 * np.pi)
    lo, hi = max(DEFAULT_D_MIN_PX, mu_d - 9 * s_d), mu_d + 12 * s_d
    xd, wd = np.polynomial.legendre.leggauss(n_d)
    d = 0.5 * (hi - lo) * xd + 0.5 * (hi + lo)
    phi_d = np.exp(-0.5 * ((d - mu_d) / s_d) ** 2) / (s_d * np.sqrt(2 * np.pi)) * 0.5 * (hi - lo) * wd
    kept = special.ndtr((mu_d - DEFAULT_D_MIN_PX) / s_d)
    U, V, D = np.meshgrid(mu_u + s_uv * t, mu_v + s_uv * t, d, indexing="ij")
    y = np.stack([U * b / D + b / 2, V * b / D, f * b / D], axis=-1) - m
    logq = -0.5 * np.einsum("...i,ij,...j->...", y, Ci, y) - 0.5 * logdet_c - 1.5 * np.log(2 * np.pi)
    logp = (-0.5 * ((U - mu_u) / s_uv) ** 2 - 0.5 * ((V - mu_v) / s_uv) ** 2 - 0.5 * ((D - mu_d) / s_d) ** 2
            - np.log(2 * np.pi * s_uv ** 2) - np.log(s_d * np.sqrt(2 * np.pi)) - np.log(kept))
    logj = np.log(f * b ** 3) - 4 * np.log(D)
    g = np.exp(0.5 * (logq + logj - logp))
    bc = np.einsum("i,j,k,ijk->", w, w, phi_d / kept, g)
    return float(np.sqrt(max(1.0 - bc, 0.0)))


def test_the_quadrature_is_exact_where_the_law_is_gaussian():
    """Far away the point is nearly Gaussian: the distance to linearisation's Gaussian falls towards 0, and
    the quadrature converges in its nodes."""
    near = exact_hellinger("linearised", 60.0)
    assert near < 0.03
    assert exact_hellinger("linearised", 11.5) == pytest.approx(exact_hellinger("linearised", 11.5, 64, 900), abs=1e-6)


def exact_crossing(method: str, limit: float, lo: float, hi: float) -> float:
    """The largest d / sigma_d in [lo, hi] where the exact distance reaches ``limit`` (scanning down from ``hi``;
    where the method is undefined it counts as beyond the limit)."""
    def excess(r):
        try:
            return exact_hellinger(method, r) - limit
        except ValueError:  # a node with d <= 0: the method is undefined there
            return 1.0

    grid = np.geomspace(hi, lo, 8)
    e = [excess(r) for r in grid]
    k = next(i for i in range(1, grid.size) if e[i] > 0 >= e[i - 1])
    return optimize.brentq(excess, grid[k], grid[k - 1], xtol=1e-4)


@pytest.mark.parametrize("method, limit", [("linearised", 0.1), ("gauss_hermite", 0.3), ("unscented", 0.3)])
def test_the_looked_up_hellinger_crossing_contains_the_exact_one(method, limit):
    thr = lookup_thresholds(shipped_curves()[0], 0.9, limit)
    row = thr[(thr["method"] == method) & (thr["criterion"] == "hellinger")].iloc[0]
    lo, hi = row["threshold_low"], row["threshold_high"]
    exact = exact_crossing(method, limit, 0.9 * lo, 1.1 * hi)
    assert lo <= exact <= hi, (method, limit, exact, lo, row["threshold"], hi)
