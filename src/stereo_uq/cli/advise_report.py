"""What ``python -m stereo_uq advise`` prints, for a reader who has not read the chapter.

Layer: apps. :func:`report_lines` turns :func:`stereo_uq.trust.advice.advise`'s (or the lookup's) table into lines
under 100 characters: the rig, the estimand, the criteria, the rule ``Z <= f b / (k sigma_d)`` with ``k``
per method, what to use beyond it, and, with calibration uncertainty, its share of ``var(Z)`` at each
method's depth.
"""

from __future__ import annotations

import textwrap

import numpy as np
import pandas as pd

from stereo_uq.calibration.share import depth_variance_shares
from stereo_uq.groundtruth.ensemble import ENSEMBLE_HELLINGER_SAMPLES
from stereo_uq.evaluation.thresholds import CROSSED_UNDEFINED, NOWHERE, UNDEFINED, WHOLE_RANGE
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.trust.curve_keys import describe_views

__all__ = ["report_lines"]


def report_lines(df: pd.DataFrame, focal_px: float, baseline_m: float, sigma_px: float, sigma_d: float,
                 d_min_px: float, coverage_min: float, hellinger_max: float, level: float = 0.95,
                 calibration=None, noise=None, pixel_only=None) -> list[str]:
    """What ``advise`` prints, for a reader who has not read the chapter: every line under 100 characters.
    ``noise``: the pixel noise model (:class:`~stereo_uq.geometry.noise.NoiseModel`; None: Gaussian);
    ``pixel_only``: with calibration sigmas, pixel noise alone under the same criteria (per method its
    ``max_depth_m`` and ``status``)."""
    cal = CalibrationSigmas.from_mapping(calibration)
    fb = focal_px * baseline_m
    out = [f"rig: f = {focal_px:g} px, b = {baseline_m:g} m; pixel noise sigma = {sigma_px:.3g} px "
           f"(disparity sigma_d = {sigma_d:.3g} px)",
           f"estimand: matches with disparity d > {d_min_px:g} px (depth Z < {fb / d_min_px:.4g} m)"]
    out += _calibration_header(df, cal)
    out += [f"a method is trusted while its {100 * level:g} % ellipsoid covers at least {coverage_min:g} of the",
            f"  Monte Carlo samples and its Hellinger distance to the exact distribution is at most "
            f"{hellinger_max:g}"]
    out += [
           "rule: trusted while Z <= f b / (k sigma_d), that is while d / sigma_d >= k:",
           f"  {'method':<14} {'k [interval]':<22} {'max depth [m] [interval]':<28} limited by"]
    for r in df.itertuples():
        if r.status == WHOLE_RANGE:
            out.append(f"  {r.method:<14} trusted over the whole range tested: to Z = {r.max_depth_m:.4g} m "
                       f"(d/sigma_d = {r.d_over_sigma_d_min:.2g})")
        elif r.status == UNDEFINED:
            out.append(f"  {r.method:<14} undefined: no Gaussian on this input {_undefined_why(cal)}")
        elif r.status == NOWHERE:
            out.append(f"  {r.method:<14} not trusted even at Z = {r.max_depth_m:.4g} m "
                       f"(d/sigma_d = {r.d_over_sigma_d_min:.3g})")
        else:
            k = f"{r.d_over_sigma_d_min:.3g} [{fb / (r.max_depth_high_m * sigma_d):.3g}, " \
                f"{fb / (r.max_depth_low_m * sigma_d):.3g}]"
            z = f"{r.max_depth_m:.4g} [{r.max_depth_low_m:.4g}, {r.max_depth_high_m:.4g}]"
            why = ("undefined beyond (a sigma point or node at d <= 0)" if r.status == CROSSED_UNDEFINED
                   else r.binding_criterion)
            out.append(f"  {r.method:<14} {k:<22} {z:<28} {why}")
    if (df["status"] == WHOLE_RANGE).any():
        out.append(f"  (the range tested stops at d/sigma_d = {df['d_over_sigma_d_min'].min():.2g}: further out the "
                   "estimand d > d_min")
        out.append("   removes a growing share of the samples and every Cartesian method has failed long before)")
    if (df["status"] == NOWHERE).all():
        out.append(f"  (no method passes both criteria even at d/sigma_d = {df['d_over_sigma_d_min'].max():.2g}: the "
                   "point keeps the noise")
        out.append("   model's non-Gaussian shape at every depth; --hellinger-max near 1 judges by coverage alone)")
    if cal.any:
        out += _calibration_lines(df, focal_px, baseline_m, sigma_px, cal)
        out += _pixel_only_lines(df, pixel_only)
    out += _beyond_lines(noise, cal)
    if df["check_consistent"].isna().all():
        cost = ("up to a few minutes with calibration sigmas: it judges the ensemble's density at every sample, with "
                "enough samples to resolve the printed interval" if cal.any else "a few seconds")
        return out + textwrap.wrap("looked up in the curves shipped with stereo_uq (no Monte Carlo run); --verify adds "
                                   f"an independent Monte Carlo check at each method's limit ({cost})", 97,
                                   subsequent_indent="  ")
    checked = df[df["status"] != UNDEFINED]
    said = [_said(v) for v in checked["check_consistent"]]
    summary = "DISAGREES" if "DISAGREES" in said else ("cannot tell for every method" if "cannot tell" in said
                                                       else "all agree")
    skipped = f" ({len(df) - len(checked)} not checked: undefined)" if len(checked) < len(df) else ""
    out.append("independent Monte Carlo check at each method's limit: " + summary + skipped)
    for r in df.itertuples():
        if r.status == UNDEFINED:
            note = f"{r.method}: not checked; {r.check_note}"
        else:
            note = f"{r.method}: {_said(r.check_consistent)}; {r.check_note}; KL {r.check_kl_nats:.3g} nats"
        out += textwrap.wrap(note, 97, initial_indent="  ", subsequent_indent="    ")
    return out


def _said(consistent) -> str:
    """A check's word: agrees, DISAGREES, or cannot tell (its tolerance wider than the printed interval)."""
    if consistent is None or (isinstance(consistent, float) and np.isnan(consistent)):
        return "cannot tell"
    return "agrees" if consistent else "DISAGREES"


def _beyond_lines(noise, cal: CalibrationSigmas | None = None) -> list[str]:
    """What to use beyond a method's depth. The inverse-depth Gaussian is exact only for Gaussian pixel noise and
    a known rig (rectified triangulation is linear in inverse depth, so a Gaussian stays a Gaussian; the rig's
    parameters enter non-linearly); no Gaussian is exact for a heavy-tailed model, so the lines say what to do
    instead."""
    if (noise is None or noise.is_gaussian) and cal is not None and cal.any:
        return ["beyond a method's depth, use the inverse-depth Gaussian of (X/Z, Y/Z, 1/Z) (method",
                "  inverse_depth): exact for a known rectified rig under Gaussian pixel noise, but with calibration",
                "  uncertainty linearised in the rig's parameters, so judged above like the others, not exact"]
    if noise is None or noise.is_gaussian:
        return ["beyond a method's depth, use the inverse-depth Gaussian of (X/Z, Y/Z, 1/Z): linearised",
                "  propagation into inverse depth (method inverse_depth), exact for a rectified rig under",
                "  Gaussian pixel noise"]
    return textwrap.wrap(
        f"under {noise.describe()} pixel noise no Gaussian is exact at any depth, the inverse-depth one included "
        "(it is the image of the noise's own shape). Instead: screen the matches that make the tails (stereo-uq "
        "noise measures them; near depth edges they are most of the outliers) and judge the rest as Gaussian; or "
        "keep the non-Gaussian shape (the Monte Carlo samples, or the empirical noise model of the workflow); or "
        "inflate sigma until the ellipsoid covers, at the cost of a region wider than the core needs.", 97,
        subsequent_indent="  ")


def _calibration_header(df: pd.DataFrame, cal: CalibrationSigmas) -> list[str]:
    """What the calibrated answer came from: the calibrated curves (``df.attrs["calibrated_curves"]``, their yaw
    ratio and input dimension) or an ensemble sweep."""
    if not cal.any:
        return []
    return _calibration_source(df, cal) + textwrap.wrap(
        "the estimand under calibration: each Monte Carlo sample's point is triangulated by its own drawn rig and "
        "kept where the disparity that rig's yaw corrects exceeds d_min, because your rig is one draw of the "
        "calibration's distribution and your points are read through it (the nominal rig's reading of the same "
        "pixels differs from it by the rig's error, which the covariances judged include).", 97,
        subsequent_indent="  ")


def _calibration_source(df: pd.DataFrame, cal: CalibrationSigmas) -> list[str]:
    """Where the calibrated answer came from (:func:`_calibration_header`): the calibrated curves' key
    (``df.attrs["calibrated_curves"]``, a :class:`~stereo_uq.trust.curves.CalibratedKey`), or an ensemble sweep."""
    if "calibrated_curves" in df.attrs:
        key = df.attrs["calibrated_curves"]
        q, n, sc = key.yaw_ratio, key.input_dim, key.scale_ratio
        b = {bl for _, bl in key.views}
        scale = "the baseline" if b == {True} else "the focal length" + (" (other sets the baseline)" if True in b else "")
        drew = [w for w, on in (("the yaw", q > 0), (scale, sc > 0),
                                ("the principal point's cx (the twin sets)", any(c > 0 for c, _ in key.views))) if on]
        kinds = (" The answer is the more cautious of " + describe_views(key.views)
                 + ", with the span of their intervals." if len(key.views) > 1 else "")
        if key.brackets:
            kinds += (f" Your parameters are correlated: the depth is then, to first order, an affine map of an "
                      "independent calibration's with the marginal yaw and a scale ratio that depends on the depth "
                      f"(from {min(k.scale_ratio for k in key.brackets):.3g} to {sc:.3g} over the curves' range), so "
                      f"the answer is the more cautious of {len(key.brackets)} such independent calibrations, with the "
                      "span of their intervals (stereo_uq.trust.curve_corr).")
        keyed = f"f sigma_yaw / sigma_d = {q:.3g}" + (f", sqrt((sigma_f/f)^2 + (sigma_b/b)^2) = {sc:.3g}" if sc > 0 else "")
        return textwrap.wrap(f"calibration uncertainty included: {cal.describe()} (one sigma). Looked up in the "
                             f"calibrated curves shipped with stereo_uq at {keyed} and an input of n = {n} (4 pixels, "
                             f"{n - 4} rig parameters; interpolated linearly between tabulated values, the "
                             "interpolation's error in the interval): "
                             + (f"their Monte Carlo drew {' and '.join(drew)} for every sample, " if drew else
                                "no yaw or scale sigma, so these are the pixel-noise curves (the parameters are inert "
                                "within their bounds), ")
                             + "the methods propagated an input of that dimension, and the other parameters lie "
                             "within the bounds the table regime_invariance measures (stereo_uq.trust.curves)." + kinds,
                             97, subsequent_indent="  ")
    return textwrap.wrap(f"calibration uncertainty included: {cal.describe()} (one sigma). The Monte Carlo draws "
                         "a rig for every sample and each method propagates (pixels, rig parameters), so the "
                         "covariances judged include it, and the exact distribution is the ensemble's: the "
                         "mixture over rigs of the exact one given the rig (its Hellinger distance estimated "
                         f"on {ENSEMBLE_HELLINGER_SAMPLES} samples a point).", 97, subsequent_indent="  ")


def _undefined_why(cal: CalibrationSigmas) -> str:
    """The input's dimension, which is why a method can have no Gaussian at all (Gauss-Hermite's tensor grid
    grows as order**n, with n = 4 pixels + the rig parameters drawn)."""
    n = 4 + len(cal.active)
    return f"(n = {n}: 4 pixels, {n - 4} rig parameters)" if n > 4 else "(n = 4 pixels)"


def _pixel_only_lines(df: pd.DataFrame, pixel_only) -> list[str]:
    """Pixel noise alone beside the calibrated verdict, under the same criteria (``pixel_only``: per method its
    ``max_depth_m`` and ``status``). A method trusted nowhere in the range gets "< Z" (its depth, if any, is nearer
    than the nearest point tested), one trusted over the whole range ">= Z"."""
    if pixel_only is None or not len(pixel_only):
        return []
    out = ["the same rig with pixel noise alone (looked up, the same criteria), to compare like with like:",
           f"  {'method':<14} {'with calibration':>18} {'pixel noise alone':>19}"]
    bounds = False
    for r in df.itertuples():
        alone = (_depth_cell(pixel_only.loc[r.method, "status"], pixel_only.loc[r.method, "max_depth_m"])
                 if r.method in pixel_only.index else "-")
        mine = _depth_cell(r.status, r.max_depth_m)
        bounds |= any(c.startswith(("<", ">")) for c in (mine, alone))
        out.append(f"  {r.method:<14} {mine:>18} {alone:>19}")
    if bounds:
        out.append("  (< Z: not trusted even at the nearest depth tested, Z; >= Z: trusted over the whole range, to Z)")
    return out


def _depth_cell(status: str, depth_m: float, unit: str = " m") -> str:
    """A method's largest trusted depth as a table cell, by its status (``unit`` after the number)."""
    if status == UNDEFINED:
        return "undefined"
    if status == NOWHERE:
        return f"< {depth_m:.4g}{unit}"
    if status == WHOLE_RANGE:
        return f">= {depth_m:.4g}{unit}"
    return f"{depth_m:.4g}{unit}"


def _percent(share: float) -> str:
    """A share in [0, 1] as a percentage of two significant digits, without an exponent ("100 %", "0.52 %")."""
    p = 100 * float(share)
    if p >= 99.5 or p == 0:
        return f"{p:.0f} %"
    return f"{float(f'{p:.2g}'):g} %"


def _calibration_lines(df, focal_px, baseline_m, sigma_px, cal) -> list[str]:
    """The calibration's share of var(Z) at each method's depth (linearised, on axis), and one rig's warning."""
    rig = RectifiedStereo(focal_px, baseline_m)
    df = df[df["status"] != UNDEFINED]  # no depth to judge the share at
    z = df["max_depth_m"].to_numpy(dtype=float)
    x = rig.project(np.column_stack([np.zeros_like(z), np.zeros_like(z), z]))
    share = 1 - depth_variance_shares(rig, x, pixel_covariance(np.full(z.size, sigma_px)), cal.as_dict())["pixels"]
    parts = [f"{m} {_percent(s)} at {d:.4g} m" for m, s, d in zip(df["method"], share, z)]
    return textwrap.wrap("calibration's share of var(Z) (linearised): " + "; ".join(parts) + ". For one rig the "
                         "calibration error is systematic, the same for every point: an ensemble region covers on "
                         "average over rigs, not for yours (chapter: one rig's systematic error).", 97,
                         subsequent_indent="  ")
