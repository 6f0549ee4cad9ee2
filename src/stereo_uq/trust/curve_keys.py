"""The keys of the calibrated curves (:mod:`stereo_uq.trust.curves`): a calibrated question's yaw ratio, scale
ratio and input dimension (:func:`calibrated_key`), and the bounds the other rig parameters answer within.

Layer: trust.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd

from stereo_uq.propagation.calibrated import CalibrationSigmas

__all__ = ["CALIBRATION_BOUNDS", "CALIBRATED_COVERAGE_MAX", "SCALE_INERT", "CalibratedKey", "calibrated_key",
           "calibrated_scales", "calibration_ratios", "scale_of", "dims_of", "scales_around", "axis_view", "LATERAL_ON_AXIS",
           "lateral_ratio", "lateral_off_axis"]


#: Below this scale ratio ``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)`` the focal length and baseline are inert
#: (the bound the invariance table measured before the curves were keyed by it; curves without scale ratios answer
#: to it).
SCALE_INERT = 1e-3


def axis_view(curves: pd.DataFrame, off_axis: bool = False) -> pd.DataFrame:
    """The rows a lookup reads: on the axis (``axis_offset`` 0), or off it: the scale-ratio sets measured off the axis
    (the focal length's lateral error, :func:`stereo_uq.trust.curve_measure.measure_curves`) and every set without a
    scale ratio, which off-axis points share exactly (pixel noise alone is invariant in the offset, and the yaw is
    keyed per point)."""
    if "axis_offset" not in curves:
        return curves if not off_axis else curves[scale_of(curves) == 0]
    a = curves["axis_offset"].to_numpy(dtype=float)
    if not off_axis:
        return curves[a == 0]
    s = scale_of(curves)
    return curves[((s == 0) & (a == 0)) | ((s > 0) & (a > 0))]


def scale_of(g: pd.DataFrame) -> np.ndarray:
    """Each row's scale ratio (0 in curves without the column)."""
    return g["scale_ratio"].to_numpy(dtype=float) if "scale_ratio" in g else np.zeros(len(g))


def dims_of(g: pd.DataFrame) -> np.ndarray:
    """Each row's input dimension (4, pixels alone, in curves without the column)."""
    return g["input_dim"].to_numpy() if "input_dim" in g else np.full(len(g), 4)


def calibrated_scales(curves: pd.DataFrame, input_dim: int, off_axis: bool = False) -> np.ndarray:
    """The scale ratios tabulated for calibrated inputs of ``input_dim`` dimensions (0 first), on or off the axis."""
    curves = axis_view(curves, off_axis)
    return np.unique(scale_of(curves[dims_of(curves) == input_dim]))


def scales_around(g: pd.DataFrame, scale_ratio: float, what: str) -> list[float]:
    """The tabulated scale ratios a lookup at ``scale_ratio`` reads: the one it equals, or the two around it."""
    grid = np.unique(scale_of(g))
    if grid.size == 1 and grid[0] == 0.0 and scale_ratio <= SCALE_INERT:
        return [0.0]
    if not grid[0] - 1e-9 <= scale_ratio <= grid[-1] * (1 + 1e-9) + 1e-12:
        raise ValueError(f"scale_ratio = {scale_ratio:g} is outside the curves' range [{grid[0]:g}, {grid[-1]:g}] "
                         f"for {what}")
    near = grid[np.isclose(grid, scale_ratio, rtol=1e-9, atol=1e-12)]
    if near.size:
        return [float(near[0])]
    j = int(np.searchsorted(grid, scale_ratio))
    return [float(grid[j - 1]), float(grid[j])]


#: The calibration the calibrated curves answer for besides the yaw and the scale they tabulate: each other rig
#: parameter's sigma as a dimensionless ratio and the largest the lookup accepts. The table ``regime_invariance``
#: measures the thresholds' shift with every one at its bound at once (and a yaw ratio of 0.5), and with sigma_cx
#: alone, against the Monte Carlo floor. cy moves Y only, linearly given d: an output map, exact for every method as
#: sigma_v is (module docstring); the pitch the same to first order in its angle; cx moves X as corr_u does (exact
#: for the truth and linearisation, not for sigma points). (At twice these bounds the unscented transform's and
#: cubature's thresholds moved beyond the floor.) The focal length and the baseline are keyed instead, by the scale
#: ratio ``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)`` (:func:`calibrated_key`): on the axis both scale the depth by
#: ``(1 + delta_f / f)(1 + delta_b / b)``, the baseline X and Y too (the point's direction moves with f only); the
#: sets draw f, and the invariance table measures the baseline in its place at the largest ratio (5.8 % at the
#: chapter's limits, 15 % at the strictest: a baseline-dominated ratio is answered that far off).
CALIBRATION_BOUNDS = {"sigma_cx/sigma_d": 0.25, "sigma_cy/sigma_d": 1.0, "f sigma_pitch/sigma_d": 0.5}
#: The largest coverage limit a calibrated lookup accepts: nearer the ellipsoid's nominal level the sigma-point
#: methods' coverage crosses its limit so flatly that the bounded parameters move the threshold beyond the floor
#: (the invariance table's calibrated rows at the limit 0.94).
CALIBRATED_COVERAGE_MAX = 0.9


def calibration_ratios(calibration, focal_px: float, baseline_m: float, sigma_d: float) -> dict:
    """The dimensionless ratios of rig-parameter sigmas the calibrated curves are keyed by (``f sigma_yaw/sigma_d``,
    ``scale``) or bounded in (:data:`CALIBRATION_BOUNDS`)."""
    cal = CalibrationSigmas.from_mapping(calibration)
    s_f, s_b = cal.sigma_focal_px / focal_px, cal.sigma_baseline_m / baseline_m
    return {"f sigma_yaw/sigma_d": focal_px * np.radians(cal.sigma_yaw_deg) / sigma_d,
            "sigma_f/f": s_f, "sigma_b/b": s_b, "scale": float(np.hypot(s_f, s_b)),
            "sigma_cx/sigma_d": cal.sigma_cx_px / sigma_d, "sigma_cy/sigma_d": cal.sigma_cy_px / sigma_d,
            "f sigma_pitch/sigma_d": focal_px * np.radians(cal.sigma_pitch_deg) / sigma_d}


class CalibratedKey(NamedTuple):
    """Where a calibrated question is looked up: ``yaw_ratio`` (``f sigma_yaw / sigma_d``), ``input_dim`` (4 + the
    parameters drawn), ``scale_ratio`` (``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)``), all dimensionless, and ``why``
    the calibrated curves cannot answer it (an empty string where they can)."""

    yaw_ratio: float
    input_dim: int
    why: str
    scale_ratio: float = 0.0


def calibrated_key(curves: pd.DataFrame, calibration, focal_px: float, baseline_m: float, sigma_d: float,
                   corr_u: float = 0.0, off_axis: bool = False) -> CalibratedKey:
    """The :class:`CalibratedKey` of a calibrated question: the calibrated curves it is looked up in (on the axis, or
    with ``off_axis`` the off-axis scale sets, :func:`axis_view`), and why they cannot answer it (``why``, an empty
    string where they can)."""
    every, curves = curves, axis_view(curves, off_axis)
    cal = CalibrationSigmas.from_mapping(calibration)
    r = calibration_ratios(cal, focal_px, baseline_m, sigma_d)
    q, n, s = r["f sigma_yaw/sigma_d"], 4 + len(cal.active), r["scale"]
    key = lambda why: CalibratedKey(q, n, why, s)  # noqa: E731
    held = curves[dims_of(curves) > 4]
    if held.empty:
        return key("the curves hold no calibrated sets")
    if cal.correlated:
        return key("correlated calibration parameters: the calibrated curves are for independent ones")
    if abs(corr_u) > 1e-12:
        return key(f"corr_u = {corr_u:g}: the calibrated curves are for corr_u = 0")
    if n not in set(held["input_dim"].unique()):
        return key(f"n = {n} inputs: the calibrated curves hold n in {sorted(set(held['input_dim'].unique()))}")
    scales = calibrated_scales(every, n, off_axis)
    s_top = float(scales[-1]) if scales[-1] > 0 else SCALE_INERT
    if s > s_top * (1 + 1e-9):
        return key(f"sqrt((sigma_f/f)^2 + (sigma_b/b)^2) = {s:.3g}: the calibrated curves hold it up to {s_top:g}"
                   + (" off the axis" if off_axis else ""))
    mine = held[held["input_dim"] == n]
    rows = mine[np.isin(scale_of(mine), scales_around(mine, s, f"n = {n}"))]
    top = float(rows.groupby(scale_of(rows))["yaw_ratio"].max().min())
    if q > top * (1 + 1e-9) + 1e-12:  # tabulated ratios carry the rounding of their unit conversions
        return key(f"f sigma_yaw / sigma_d = {q:.3g}: the calibrated curves hold it up to {top:g}"
                   + (f" at this scale ratio ({s:.3g})" if top < float(held["yaw_ratio"].max()) * (1 - 1e-9) else ""))
    over = [f"{k} = {r[k]:.3g} > {b:g}" for k, b in CALIBRATION_BOUNDS.items() if r[k] > b]
    if over:
        return key("beyond the calibrated curves' bounds: " + ", ".join(over))
    return key("")


#: Off the axis the focal length's error is a lateral error of ``|a| sigma_f`` px beside the pixels' lateral sigma
#: ``sigma_u' = sd((uL + uR) / 2)``; while it is at most this fraction of that, the on-axis curves answer (its
#: variance is then 1 % of the pixels'), beyond it the more cautious of the on- and off-axis ones
#: (:func:`stereo_uq.trust.curves.cautious_thresholds`; measured: with sigma_f / f = 0.02 the off-axis sets' thresholds
#: are 5-7 % higher at a = 0.2, 0.5 and 0.8 alike, where the lateral error is 8 to 32 times the pixels' lateral
#: sigma: beyond a few times it, a larger a only rescales the lateral direction).
LATERAL_ON_AXIS = 0.1


def lateral_ratio(axis_offset, sigma_focal_px: float, cov_px) -> np.ndarray:
    """``|a| sigma_f / sigma_u'`` (dimensionless): the focal length's lateral error off the axis over the pixels'
    lateral sigma, for offsets ``a = (u_R - c_x) / f`` and pixel covariances ``(4, 4)`` or ``(M, 4, 4)`` (px^2)."""
    c = np.asarray(cov_px, dtype=float)
    s_u = 0.5 * np.sqrt(c[..., 0, 0] + 2 * c[..., 0, 2] + c[..., 2, 2])
    return np.abs(np.asarray(axis_offset, dtype=float)) * float(sigma_focal_px) / s_u


def lateral_off_axis(axis_offset, sigma_focal_px: float, cov_px) -> np.ndarray:
    """Where the focal length's error is a lateral error the on-axis curves do not hold: :func:`lateral_ratio` above
    :data:`LATERAL_ON_AXIS` (bool, per offset)."""
    return lateral_ratio(axis_offset, sigma_focal_px, cov_px) > LATERAL_ON_AXIS
