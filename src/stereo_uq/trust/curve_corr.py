"""Correlated calibration parameters (every real calibration's: a chessboard calibration's baseline and yaw correlate
by 0.99) looked up in the calibrated curves, which draw independent ones: :func:`decorrelated`.

Layer: trust. Only the scale ``s = delta_f / f + delta_b / b`` and the yaw's disparity offset ``o = f psi`` move the
depth: ``Z = f b (1 + s) / (d0 + u)`` with ``u = n + o`` (``n`` the pixels' disparity noise, ``sigma_d``), so a
correlation of ``s`` with ``o`` is a correlation of ``s`` with ``u``. Writing ``s = beta u + s_perp`` with
``beta = cov(s, o) / (sigma_d^2 + sigma_o^2)`` and ``s_perp`` independent of ``u``,

    (1 + beta u + s_perp) / (d0 + u) = beta + (1 - beta d0 + s_perp) / (d0 + u),

so the depth is ``f b beta + (1 - beta d0)`` times the depth of an independent calibration with the same yaw and the
scale ``s_perp / (1 - beta d0)``: an affine map of it, which changes no Hellinger distance and no coverage of an
ellipsoid that moves with it. Its scale ratio is

    s_eff(k) = sqrt(var(s) - cov(s, o)^2 / (sigma_d^2 + sigma_o^2)) / |1 - cov(s, o) k sigma_d / (sigma_d^2 + sigma_o^2)|

at ``d0 = k sigma_d``, with the marginal yaw ratio. The rest is first order: X and Y are ``Z`` times the lateral and
row errors (cx, cy, the pitch, the pixels'), whose correlations with each other are a linear map of (X, Y) and
with the disparity's a shear ``X - c Z`` to first order in ``beta d0``; they are left out. The threshold's ``k`` is
what is looked up, so the lookup takes the more cautious of the independent calibrations at the ends of the curves'
range of ``k`` (and at every tabulated scale ratio between), with the span of their intervals
(:func:`stereo_uq.trust.curves.cautious_thresholds`), and refuses where ``|beta d0|`` exceeds
:data:`DECORRELATION_MAX` there. Checked against a correlated Monte Carlo of the shipped chessboard calibration
(``tests/trust/test_correlated.py``).
"""
from __future__ import annotations

import numpy as np

from stereo_uq.propagation.calibrated import CalibrationSigmas

__all__ = ["DECORRELATION_MAX", "decorrelated", "decorrelated_brackets"]

#: The largest ``|beta d0|`` (module docstring) over the curves' range at which a correlated calibration is looked
#: up: the terms left out are of that relative order.
DECORRELATION_MAX = 0.25


def _moments(cal: CalibrationSigmas, focal_px: float, baseline_m: float) -> tuple[float, float, float, float]:
    """``(var(s), cov(s, o), var(o), baseline share of var(s))`` of the scale ``s`` and the yaw's offset ``o = f psi``
    (px), from the parameters' covariance."""
    C, f, b = cal.covariance, float(focal_px), float(baseline_m)
    var_s = C[0, 0] / f**2 + C[1, 1] / b**2 + 2 * C[0, 1] / (f * b)
    cov_so = f * (C[0, 4] / f + C[1, 4] / b)
    share = float(np.clip((C[1, 1] / b**2 + C[0, 1] / (f * b)) / var_s, 0.0, 1.0)) if var_s > 0 else 0.0
    return float(var_s), float(cov_so), float(f**2 * C[4, 4]), share


def decorrelated(cal: CalibrationSigmas, focal_px: float, baseline_m: float, sigma_d: float,
                 k: float) -> tuple[CalibrationSigmas, float]:
    """The independent calibration whose depth at ``d / sigma_d = k`` is the correlated ``cal``'s up to an affine map
    (module docstring), and ``beta d0``: the marginal sigmas, the focal length and the baseline rescaled to the scale
    ratio ``s_eff(k)`` (each keeping its share of the scale's variance; one that is drawn stays drawn)."""
    var_s, cov_so, var_o, share = _moments(cal, focal_px, baseline_m)
    u2 = float(sigma_d) ** 2 + var_o
    bd = cov_so * float(k) * float(sigma_d) / u2
    s_eff = max(np.sqrt(max(var_s - cov_so**2 / u2, 0.0)) / abs(1.0 - bd), 1e-9)  # a drawn parameter stays drawn
    if cal.sigma_focal_px > 0 and cal.sigma_baseline_m > 0:
        share = float(np.clip(share, 1e-6, 1 - 1e-6))
    sig = dict(cal.as_dict(), sigma_focal_px=float(s_eff * np.sqrt(1 - share) * focal_px) if cal.sigma_focal_px else 0.0,
               sigma_baseline_m=float(s_eff * np.sqrt(share) * baseline_m) if cal.sigma_baseline_m else 0.0)
    return CalibrationSigmas(**sig), float(bd)


def decorrelated_brackets(cal: CalibrationSigmas, focal_px: float, baseline_m: float, sigma_d: float,
                          k_range: tuple[float, float], tabulated_scales=()) -> tuple[tuple[CalibrationSigmas, ...], str]:
    """The independent calibrations a correlated ``cal`` is looked up at (:func:`decorrelated` at both ends of the
    curves' ``k_range``, and at the ``tabulated_scales`` between their scale ratios), and why it cannot be (an empty
    string where it can)."""
    ends = [decorrelated(cal, focal_px, baseline_m, sigma_d, k) for k in k_range]
    worst = max(ends, key=lambda e: abs(e[1]))
    if abs(worst[1]) > DECORRELATION_MAX:
        k = k_range[ends.index(worst)]
        return (), (f"correlated calibration parameters: the scale's correlation with the yaw's offset moves the "
                    f"depth's scale by {worst[1]:+.0%} at d/sigma_d = {k:g} (beta d0; the lookup's reduction to "
                    f"independent parameters holds to first order in it, up to {DECORRELATION_MAX:g})")
    out = [e[0] for e in ends]
    ratio = [float(np.hypot(c.sigma_focal_px / focal_px, c.sigma_baseline_m / baseline_m)) for c in out]
    lo, hi = min(ratio), max(ratio)
    for s in tabulated_scales:
        if lo < s < hi:
            t = s / hi
            c = out[ratio.index(hi)]
            out.append(CalibrationSigmas(**dict(c.as_dict(), sigma_focal_px=c.sigma_focal_px * t,
                                                sigma_baseline_m=c.sigma_baseline_m * t)))
    return tuple(dict.fromkeys(out)), ""
