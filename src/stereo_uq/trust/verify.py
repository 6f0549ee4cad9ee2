"""``advise --verify``: the shipped curves' answer checked on this rig by a Monte Carlo run that can tell whether
the truth lies in the printed interval (issue 36, item 3).

Layer: trust. A crossed method's answer is an interval ``[k_low, k_high]`` of ``d / sigma_d`` (the printed depths,
reversed). The check runs a fresh Monte Carlo at both ends: at ``k_high`` (the near end) the method must pass its
binding criterion and every other one, at ``k_low`` (the far end) fail the binding one, each within 3 standard
errors of the check's own Monte Carlo (a closed-form value has none, and a value equal to its limit within them
agrees). So the truth outside the printed interval puts one end on the wrong side: DISAGREES.

That decides only if the check's tolerance is narrower than the interval: its crossing, located to ``+- 3 se``
over the criterion's slope between the ends, must lie within half the interval's width. Where it does not, the
samples are raised to what would (up to :data:`MAX_SAMPLES` per point, :data:`MAX_ENSEMBLE_SAMPLES` with calibration
uncertainty, whose Hellinger distance is then judged on every sample) and the check runs again; where even that
cannot tell, it says so (``check_consistent`` None) instead of agreeing. Methods trusted over the whole range or
nowhere, and undefined ones, are checked at their one point as before (:func:`stereo_uq.trust.advice.advise`'s
boundary check).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.evaluation.thresholds import CRITERIA, CROSSED, DEFAULT_LIMITS, TRUST_CRITERIA, UNDEFINED
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, sigma_disparity_px
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.trust.advice import _boundary_check, _check_samples, _checked_inputs, _in_depth, _passes, looked_up
from stereo_uq.trust.curve_keys import lateral_at
from stereo_uq.trust.sweeps import SWEEP_BLOCK, SWEEP_GROUPS, sweep

__all__ = ["verify_lookup", "bracket_check", "MAX_SAMPLES", "MAX_ENSEMBLE_SAMPLES", "RESOLUTION"]

#: The most Monte Carlo samples per point the check raises itself to.
MAX_SAMPLES = 4 * 1024 * 1024
#: The same with calibration uncertainty, where every sample's Hellinger term needs the ensemble's density (about
#: 8 microseconds a sample): the check judges the distance on all its samples, not the pipeline's first 65536.
MAX_ENSEMBLE_SAMPLES = 1024 * 1024
#: The check decides where its crossing is located to within this fraction of the printed interval's width.
RESOLUTION = 0.5


def _side(v: float, lim: float, tol: float, bad: str, want_pass: bool) -> bool:
    """Is ``v`` on the wanted side of ``lim`` (passing or failing), allowing ``tol``?"""
    if want_pass:
        return _passes(v, lim, tol, bad)
    return (v <= lim + tol) if bad == "below" else (v >= lim - tol)


def bracket_check(near: pd.Series, far: pd.Series, k_near: float, k_far: float, limits: dict, binding: str,
                  depth_of, criteria=TRUST_CRITERIA) -> tuple[bool | None, str, float]:
    """One crossed method's check from its Monte Carlo rows at the interval's near (``k_near``) and far (``k_far``)
    ends of ``d / sigma_d``: ``(ok, note, resolution)``; ``ok`` None where the tolerance is too wide to tell,
    ``resolution`` the half-width in ``d / sigma_d`` the check locates the crossing to; ``depth_of``: ``k -> Z`` (m)."""
    col, se, bad, _ = CRITERIA[binding]
    lim = limits[binding]
    v_n, v_f = float(near[col]), float(far[col])
    t_n, t_f = 3 * float(near[se]), 3 * float(far[se])
    floor = 1e-9 * max(1.0, abs(lim))  # a closed form: the rounding of an exact tie
    width = k_near - k_far
    slope = abs(v_n - v_f) / width if width > 0 else np.inf
    tol = max(t_n, t_f)
    resolution = tol / slope if slope > 0 else (0.0 if tol == 0 else np.inf)
    ok = bool(near["method_valid"]) and _side(v_n, lim, t_n + floor, bad, True) \
        and _side(v_f, lim, t_f + floor, bad, False)
    notes = [f"{binding} {v_n:.3g} at the interval's near end {depth_of(k_near):.4g} m and {v_f:.3g} at its far "
             f"end {depth_of(k_far):.4g} m, limit {lim:g} (+- {t_n:.2g}, {t_f:.2g})"]
    for crit in (c for c in TRUST_CRITERIA if c in criteria and c != binding):
        c_col, c_se, c_bad, _ = CRITERIA[crit]
        v, t = float(near[c_col]), 3 * float(near[c_se])
        within = _side(v, limits[crit], t + 1e-9 * max(1.0, abs(limits[crit])), c_bad, True)
        ok &= within
        notes.append(f"{crit} {v:.3g} {'within' if within else 'beyond'} its limit {limits[crit]:g} at the near end "
                     f"(+- {t:.2g})")
    if width > 0 and np.isfinite(resolution):
        z_lo, z_hi = depth_of(k_near + resolution), depth_of(max(k_near - resolution, 1e-12))
        notes.append(f"the check's tolerance: +- {resolution:.2g} in d/sigma_d ({z_lo:.4g}-{z_hi:.4g} m at the near end)")
    ok = bool(ok)
    decided = width <= 0 or resolution <= RESOLUTION * width
    if ok and not decided:  # nothing seen on the wrong side, but the check could not have seen a near miss
        return None, "; ".join(notes) + "; too wide to tell", resolution
    return ok, "; ".join(notes), resolution  # a side beyond its tolerance is a miss at any resolution


def _samples_for(samples: int, resolution: float, width: float, cap: int = MAX_SAMPLES) -> int:
    """The samples that would locate the crossing to :data:`RESOLUTION` of the width (se falls as 1/sqrt(n)), at
    most ``cap``."""
    need = samples * (resolution / (RESOLUTION * width)) ** 2 * 1.2
    step = SWEEP_BLOCK * SWEEP_GROUPS
    return int(min(cap, max(samples, -(-need // step) * step)))


def verify_lookup(focal_px: float, baseline_m: float, sigma_px: float, methods, coverage_min: float,
                  hellinger_max: float, level: float = 0.95, corr_u: float = 0.0, noise=None, samples: int = 200_000,
                  seed: int = 1, d_min_px: float = DEFAULT_D_MIN_PX, kl_max: float = DEFAULT_LIMITS["kl"],
                  calibration=None, thresholds=None, axis_offset: float = 0.0):
    """The shipped curves' answer (:func:`~stereo_uq.trust.advice.looked_up`) checked on this rig: ``(verdict,
    thresholds)`` as :func:`~stereo_uq.trust.advice.advise`, the ``check_*`` columns filled (module docstring);
    ``check_samples`` says how many samples a point took. ``thresholds``: a regime table to check instead of the
    lookup's (a test perturbs one to see the check catch it). ``axis_offset``: points at ``a = (u_R - c_x) / f``
    (``calibration`` as on the axis): the lookup's at that offset (the yaw scaled, the focal length's lateral error
    where it matters) checked by a Monte Carlo of points there."""
    methods, d_min_px = _checked_inputs(focal_px, baseline_m, sigma_px, corr_u, methods, d_min_px)
    _check_samples(samples)
    key = "gaussian" if noise is None else noise.key
    cal, a = CalibrationSigmas.from_mapping(calibration), float(axis_offset)
    if thresholds is None:
        _, thresholds, _ = looked_up(focal_px, baseline_m, sigma_px, methods, coverage_min, hellinger_max, level,
                                     corr_u, key, calibration=cal.off_axis(a),
                                     off_axis=lateral_at(a, cal.sigma_focal_px, sigma_px, corr_u))
    verdict = thresholds[thresholds["criterion"] == "verdict"].set_index("method")
    limits = {"coverage": coverage_min, "hellinger": hellinger_max, "kl": kl_max}
    crossed = [m for m in methods if verdict.loc[m, "status"] == CROSSED]
    rest = [m for m in methods if m not in crossed]
    out = {}
    if rest:
        single = _boundary_check(focal_px, baseline_m, sigma_px, corr_u, rest, verdict, limits, tuple(CRITERIA),
                                 samples, seed, level, d_min_px, noise=noise, calibration=cal, axis_offset=a)
        for r in single.to_dict("records"):
            out[r["method"]] = {**r, "check_samples": samples if verdict.loc[r["method"], "status"] != UNDEFINED else 0}
    fb, sd = focal_px * baseline_m, sigma_disparity_px(sigma_px, corr_u)
    cap = MAX_ENSEMBLE_SAMPLES if cal.any else MAX_SAMPLES
    for m in crossed:
        v = verdict.loc[m]
        depth = _in_depth(m, v, fb, sd)
        k_near, k_far = float(v["threshold_high"]), float(v["threshold_low"])
        n = samples
        while True:
            rows = sweep(focal_px, baseline_m, sigma_px, [k_near, k_far], corr_u, [m], n, seed, level, d_min_px,
                         calibration=cal, noise=noise, hellinger_samples=n if cal.any else None,
                         axis_offset=a).sort_values("point_id")
            near, far = rows.iloc[0], rows.iloc[1]
            ok, note, res = bracket_check(near, far, k_near, k_far, limits, depth["binding_criterion"],
                                          lambda k: fb / (k * sd))
            width = k_near - k_far
            if ok is not None or n >= cap or not np.isfinite(res) or width <= 0:
                break
            n = _samples_for(n, res, width, cap)
        out[m] = {**depth, "check_coverage": near["coverage"], "check_hellinger": near["hellinger_exact"],
                  "check_kl_nats": near["kl_mc_method_nats"], "check_consistent": ok,
                  "check_note": f"{note} ({n} samples a point)", "check_samples": n}
    return pd.DataFrame([out[m] for m in methods]), thresholds
