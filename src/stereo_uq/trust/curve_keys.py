"""The keys of the calibrated curves (:mod:`stereo_uq.trust.curves`): a calibrated question's yaw ratio, scale
ratio, input dimension and the kinds of sets that answer it (the cx twins, the baseline's scale sets:
:func:`calibrated_key`, :func:`set_view`), and the bounds the other rig parameters answer within.

Layer: trust.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
import pandas as pd

from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.trust.curve_corr import decorrelated_brackets
from stereo_uq.trust.curve_memo import _memo, own_table

__all__ = ["CALIBRATION_BOUNDS", "CALIBRATED_COVERAGE_MAX", "SCALE_INERT", "CalibratedKey", "calibrated_key",
           "calibrated_scales", "calibration_ratios", "scale_of", "dims_of", "cx_of", "cx_twins", "share_of",
           "baseline_sets", "set_view", "kind_view", "describe_views", "SHARE_PURE", "scales_around", "axis_view",
           "LATERAL_ON_AXIS", "lateral_ratio", "lateral_off_axis", "lateral_at"]


#: Below this scale ratio ``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)`` the focal length and baseline are inert
#: (the bound the invariance table measured before the curves were keyed by it; curves without scale ratios answer
#: to it).
SCALE_INERT = 1e-3


def axis_view(curves: pd.DataFrame, off_axis: bool = False) -> pd.DataFrame:
    """:func:`_axis_view`, memoised on the package's own tables (the frame then shared: do not modify it)."""
    return _memo(_axis_view, curves, bool(off_axis))


def _axis_view(curves: pd.DataFrame, off_axis: bool = False) -> pd.DataFrame:
    """The rows a lookup reads: on the axis (``axis_offset`` 0), or off it: the scale-ratio sets measured off the axis
    (the focal length's lateral error, :func:`stereo_uq.trust.curve_measure.measure_curves`) and every set without a
    scale ratio, which off-axis points share exactly (pixel noise alone is invariant in the offset, and the yaw is
    keyed per point); of a table holding several kinds of sets, the default kind: the smallest cx ratio (0, the sets
    without cx) and the scale sets that draw the focal length (the others are read through :func:`set_view`)."""
    keep = np.ones(len(curves), bool)  # one filter of the whole table at the end (it is large)
    if "cx_ratio" in curves:
        c = curves["cx_ratio"].to_numpy(dtype=float)
        if c.size and (c != c.min()).any():
            keep &= c == c.min()
    s = scale_of(curves)
    if "baseline_share" in curves:
        b = baseline_sets(curves)
        if (b & keep).any() and (~b & (s > 0) & keep).any():
            keep &= ~b
    if "axis_offset" not in curves:
        if off_axis:
            keep &= s == 0
    else:
        a = curves["axis_offset"].to_numpy(dtype=float)
        keep &= (((s == 0) & (a == 0)) | ((s > 0) & (a > 0))) if off_axis else a == 0
    return curves if keep.all() else curves[keep]


def scale_of(g: pd.DataFrame) -> np.ndarray:
    """Each row's scale ratio (0 in curves without the column)."""
    return g["scale_ratio"].to_numpy(dtype=float) if "scale_ratio" in g else np.zeros(len(g))


def dims_of(g: pd.DataFrame) -> np.ndarray:
    """Each row's input dimension (4, pixels alone, in curves without the column)."""
    return g["input_dim"].to_numpy() if "input_dim" in g else np.full(len(g), 4)


def cx_of(g: pd.DataFrame) -> np.ndarray:
    """Each row's cx ratio ``sigma_cx / sigma_d`` (0 in curves without the column: sets not keyed by cx)."""
    return g["cx_ratio"].to_numpy(dtype=float) if "cx_ratio" in g else np.zeros(len(g))


def cx_twins(curves: pd.DataFrame) -> np.ndarray:
    """The cx ratios of the twin sets the curves hold (sorted; empty without them)."""
    c = np.unique(cx_of(curves))
    return c[c > 0]


def share_of(g: pd.DataFrame) -> np.ndarray:
    """Each row's baseline share ``(sigma_b / b)^2 / scale_ratio^2`` (0 in curves without the column: the focal
    length drawn, or no scale)."""
    return g["baseline_share"].to_numpy(dtype=float) if "baseline_share" in g else np.zeros(len(g))


def baseline_sets(g: pd.DataFrame) -> np.ndarray:
    """Which rows belong to scale sets that draw the baseline (bool per row; the sets without a scale ratio draw
    neither)."""
    return (share_of(g) >= 0.5) & (scale_of(g) > 0)


def set_view(curves: pd.DataFrame, cx_ratio: float = 0.0, baseline: bool = False) -> pd.DataFrame:
    """The calibrated curves of one kind, read like the curves themselves: the sets at one cx ratio (``sigma_cx /
    sigma_d``: 0, or the twin sets that draw cx at it), with the scale sets that draw the baseline instead of the focal
    length if ``baseline`` (the sets without a scale ratio belong to both; a twin view holds no pixel-only sets); an
    error naming what the curves hold where they hold none of that kind."""
    at = np.isclose(cx_of(curves), float(cx_ratio), rtol=1e-9, atol=0)
    if cx_ratio and not at.any():
        raise ValueError(f"the curves hold cx twin sets at sigma_cx / sigma_d in {cx_twins(curves).tolist()}, "
                         f"not {float(cx_ratio):g}")
    s, b = scale_of(curves), baseline_sets(curves)
    keep = at & ((s == 0) | (b if baseline else ~b))
    if baseline and not (keep & (s > 0)).any():
        raise ValueError("the curves hold no scale sets that draw the baseline"
                         + (f" at sigma_cx / sigma_d = {float(cx_ratio):g}" if cx_ratio else ""))
    return curves[keep]


def kind_view(curves: pd.DataFrame, cx_ratio: float = 0.0, baseline: bool = False) -> pd.DataFrame:
    """:func:`set_view`, memoised on the package's own tables (so that every lookup in it is memoised too; the frame
    is shared: do not modify it); the default kind is ``curves`` itself."""
    if not cx_ratio and not baseline:
        return curves
    return _memo(set_view, curves, float(cx_ratio), bool(baseline))


def describe_views(views) -> str:
    """The kinds of sets of a :class:`CalibratedKey`'s ``views`` in words ("the sets without cx and the twin sets that
    draw cx at sigma_cx/sigma_d = 30", ...); each kind named by what tells it from the others."""
    cx, b = any(c > 0 for c, _ in views), any(bl for _, bl in views)

    def one(c, bl):
        parts = ([f"drawing cx at {c:g} sigma_d" if c else "without cx"] if cx else []) + (
            ["drawing the baseline" if bl else "drawing the focal length"] if b else [])
        return "the sets " + " and ".join(parts) if parts else "the calibrated sets"

    return " and ".join(one(*v) for v in views) if len(views) < 3 else ", ".join(one(*v) for v in views[:-1]) + \
        " and " + one(*views[-1])


def calibrated_scales(curves: pd.DataFrame, input_dim: int, off_axis: bool = False) -> np.ndarray:
    """The scale ratios tabulated for calibrated inputs of ``input_dim`` dimensions (0 first), on or off the axis
    (memoised on the package's own tables; shared: do not modify it)."""
    return _memo(_calibrated_scales, curves, int(input_dim), bool(off_axis))


def _calibrated_scales(curves: pd.DataFrame, input_dim: int, off_axis: bool) -> np.ndarray:
    curves = axis_view(curves, off_axis)
    return np.unique(scale_of(curves[dims_of(curves) == input_dim]))


def _scale_grid(g: pd.DataFrame) -> np.ndarray:
    return np.unique(scale_of(g))


def scales_around(g: pd.DataFrame, scale_ratio: float, what: str) -> list[float]:
    """The tabulated scale ratios a lookup at ``scale_ratio`` reads: the one it equals, or the two around it."""
    grid = _memo(_scale_grid, g)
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


#: The calibration the calibrated curves answer for besides the yaw and the scale they tabulate: the largest sigma
#: of each other rig parameter the lookup accepts, as a dimensionless ratio or an angle. The table
#: ``regime_invariance`` measures the thresholds' shift with every one at its bound at once (and a yaw ratio of 0.5),
#: and with sigma_cx alone, against the Monte Carlo floor.
#:
#: - cy moves Y alone, linearly given d, as the rows' noise does: ``Y - (v_bar0 - cy) Z / f`` is then the pixels'
#:   and cy's row errors times ``Z / f``, an output map of their sum, exact for every method (the sigma points that
#:   move the row sit at the nominal depth, as the row noise's do). Measured at 30 sigma_d: within the floor.
#: - The pitch moves the right row by ``f tan``-curved amounts, ``f (1 + c^2) phi`` to first order: an inert row
#:   error as cy's, whatever its size against sigma_d; what is not inert is the curvature, which grows with the angle
#:   itself (relatively ``c phi``), so its bound is an angle (deg). Measured alone at 1 deg (17.7 sigma_d on the
#:   curve rig): within the floor. With the focal length drawn too (sigma_f / f = 0.02) the row offset ``f' phi`` is
#:   a product of drawn parameters, and with cy drawn as well the rows tie cy, ``f' phi`` and the pixels in one ridge
#:   that bends with ``f'`` in the angle: the ensemble density's Gaussian proposal in the angle missed it (its weights
#:   heavy-tailed, its estimate dependent on which fixed normals it drew), and the invariance table's every-bound row
#:   moved the thresholds by -15 % at H 0.1 at 1 deg, an artefact the bound was once held at 0.25 deg for. The proposal
#:   now draws the pitch as its offset ``f' phi`` (px; :mod:`stereo_uq.groundtruth.ensemble`), where the ridge is
#:   straight: four draws of any seed agree with 4096 to 3e-4 in log p (the angle: up to 0.25), and the every-bound
#:   row (cy 30 sigma_d, cx 0.25 sigma_d, f 2 %, yaw ratio 0.5, full config, 262144 samples) moves every threshold at
#:   H 0.1 and coverage 0.9 by -1.9 % to +0.8 % at 1 deg (intervals 1.9-3.8 %), at H 0.05 by -1.3 % to +1.8 %
#:   (intervals 7-8 %; the inverse-depth Gaussian -2.0 %, interval 0.3 %: a lookup more cautious than the truth), at
#:   H 0.3 the unscented transform and cubature by -2 % (interval 1 %, at every pitch alike: cx's and cy's, not the
#:   pitch's, and cautious). At 0.5 and 0.25 deg: H 0.1 within +-0.6 %, H 0.05 +4 % to +10 % (linearised at 0.25 deg
#:   +9.6 %, its interval 7.7 %). So the bound is 1 deg, beyond real chessboard calibrations' 0.31-0.48 deg.
#: - cx moves X alone at the nominal depth, as corr_u's common part does: exact for the truth, linearisation, second
#:   order and Gauss-Hermite, not for the unscented transform and cubature, whose points along it sit at the nominal
#:   depth where the truth's X spread comes at every depth (their thresholds move 5 % at H 0.3 and 30 % at coverage
#:   0.94 once sigma_cx exceeds sigma_d, and no further: measured to 30 sigma_d). Within this bound the sets without
#:   cx answer; beyond it, up to the largest tabulated ``cx_ratio``, the more cautious of those and the twin sets
#:   that draw cx (:func:`set_view`, :func:`calibrated_key`), with the span of both intervals.
#:
#: The focal length and the baseline are keyed instead, by the scale ratio ``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)``
#: (:func:`calibrated_key`): on the axis both scale the depth by ``(1 + delta_f / f)(1 + delta_b / b)``, the baseline
#: X and Y too (the point moves along its ray; its direction moves with f only). Not the same: the baseline in the
#: focal length's place moved the thresholds by 5.8 % at the chapter's limits and 15 % at the strictest (the tabulated
#: sets: 3.9 % and 19.7 %), so the scale sets are tabulated drawing each (``baseline_share`` 0 and 1), and a ratio of
#: both is looked up in both (:data:`SHARE_PURE`).
CALIBRATION_BOUNDS = {"sigma_cx/sigma_d": 0.25, "sigma_cy/sigma_d": 30.0, "sigma_pitch_deg": 1.0}
#: The largest coverage limit a calibrated lookup accepts: nearer the ellipsoid's nominal level the sigma-point
#: methods' coverage crosses its limit so flatly that the bounded parameters move the threshold beyond the floor
#: (the invariance table's calibrated rows at the limit 0.94).
CALIBRATED_COVERAGE_MAX = 0.9


def calibration_ratios(calibration, focal_px: float, baseline_m: float, sigma_d: float) -> dict:
    """The dimensionless ratios of rig-parameter sigmas the calibrated curves are keyed by (``f sigma_yaw/sigma_d``,
    ``scale``, ``sigma_cx/sigma_d`` beyond its bound) or bounded in (:data:`CALIBRATION_BOUNDS`; the pitch as its
    angle, deg)."""
    cal = CalibrationSigmas.from_mapping(calibration)
    s_f, s_b = cal.sigma_focal_px / focal_px, cal.sigma_baseline_m / baseline_m
    scale = float(np.hypot(s_f, s_b))
    return {"f sigma_yaw/sigma_d": focal_px * np.radians(cal.sigma_yaw_deg) / sigma_d,
            "sigma_f/f": s_f, "sigma_b/b": s_b, "scale": scale, "baseline_share": s_b**2 / scale**2 if scale else 0.0,
            "sigma_cx/sigma_d": cal.sigma_cx_px / sigma_d, "sigma_cy/sigma_d": cal.sigma_cy_px / sigma_d,
            "sigma_pitch_deg": cal.sigma_pitch_deg}


#: A scale ratio whose focal length (baseline) holds at most this share of its variance is looked up in the sets that
#: draw the baseline (focal length) alone; between, in both (:func:`calibrated_key`): the other parameter then moves
#: the thresholds by at most this share of what the invariance table measures for the whole swap.
SHARE_PURE = 0.01


class CalibratedKey(NamedTuple):
    """Where a calibrated question is looked up: ``yaw_ratio`` (``f sigma_yaw / sigma_d``), ``input_dim`` (4 + the
    parameters drawn), ``scale_ratio`` (``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)``), all dimensionless, ``why``
    the calibrated curves cannot answer it (an empty string where they can), and ``views``: the kinds of sets
    (:func:`set_view`, pairs ``(cx_ratio, baseline)``) whose answers the lookup takes the more cautious of: the
    default sets alone, or also the cx twins (sigma_cx beyond its bound, :data:`CALIBRATION_BOUNDS`), and the sets
    that draw the baseline in place of or beside the focal length (:data:`SHARE_PURE`). ``brackets``: for correlated
    parameters, the keys of the independent calibrations the lookup takes the more cautious of
    (:mod:`stereo_uq.trust.curve_corr`; this key is then the one of the largest scale ratio among them)."""

    yaw_ratio: float
    input_dim: int
    why: str
    scale_ratio: float = 0.0
    views: tuple = ((0.0, False),)
    brackets: tuple = ()


def calibrated_key(curves: pd.DataFrame, calibration, focal_px: float, baseline_m: float, sigma_d: float,
                   corr_u: float = 0.0, off_axis: bool = False) -> CalibratedKey:
    """The :class:`CalibratedKey` of a calibrated question: the calibrated curves it is looked up in (on the axis, or
    with ``off_axis`` the off-axis scale sets, :func:`axis_view`; with sigma_cx beyond its bound or a baseline in the
    scale ratio, the other kinds of sets too, :func:`set_view`, each of which must answer), and why they cannot answer
    it (``why``, an empty string where they can)."""
    return _memo(_calibrated_key, curves, CalibrationSigmas.from_mapping(calibration), float(focal_px),
                 float(baseline_m), float(sigma_d), float(corr_u), bool(off_axis))


def _calibrated_key(curves, cal: CalibrationSigmas, focal_px, baseline_m, sigma_d, corr_u, off_axis) -> CalibratedKey:
    if cal.correlated:
        return _correlated_key(curves, cal, focal_px, baseline_m, sigma_d, corr_u, off_axis)
    r = calibration_ratios(cal, focal_px, baseline_m, sigma_d)
    q, n, s = r["f sigma_yaw/sigma_d"], 4 + len(cal.active), r["scale"]
    cx, w, why, cxs = r["sigma_cx/sigma_d"], r["baseline_share"], "", [0.0]
    if cx > CALIBRATION_BOUNDS["sigma_cx/sigma_d"] * (1 + 1e-9):
        held = cx_twins(curves)
        if not held.size:
            why = (f"sigma_cx/sigma_d = {cx:.3g} > {CALIBRATION_BOUNDS['sigma_cx/sigma_d']:g}: the curves hold no "
                   "twin sets that draw cx")
        elif cx > held[-1] * (1 + 1e-9):
            why = f"sigma_cx/sigma_d = {cx:.3g}: the calibrated curves hold it up to {held[-1]:g}"
        else:
            cxs.append(float(held[-1]))
    bs = [False] if s <= SCALE_INERT or w <= SHARE_PURE else [True] if w >= 1 - SHARE_PURE else [False, True]
    views = tuple((c, b) for c in cxs for b in bs)
    for c, b in views if not why else ():
        try:
            view = kind_view(curves, c, b)
        except ValueError as exc:
            why = str(exc)
            break
        # the baseline's error moves a point along its ray: its sets are on the axis, and hold off it
        why = _why(view, cal, r, corr_u, off_axis and not b, len(cxs) > 1)
        if why:
            why += f" (in {describe_views([(c, b)])})" if (c, b) != (0.0, False) else ""
            break
    return CalibratedKey(q, n, why, s, views if not why else ((0.0, False),))


def _correlated_key(curves, cal: CalibrationSigmas, focal_px, baseline_m, sigma_d, corr_u, off_axis) -> CalibratedKey:
    """A correlated calibration's key: its independent brackets' (:func:`stereo_uq.trust.curve_corr.decorrelated_brackets`
    over the curves' range of d / sigma_d), each of which must answer."""
    r = calibration_ratios(cal, focal_px, baseline_m, sigma_d)
    q, n = r["f sigma_yaw/sigma_d"], 4 + len(cal.active)
    grid = curves["d_over_sigma_d"].to_numpy(dtype=float)
    cals, why = decorrelated_brackets(cal, focal_px, baseline_m, sigma_d, (float(grid.min()), float(grid.max())),
                                      np.unique(scale_of(curves)))
    if why:
        return CalibratedKey(q, n, why)
    keys = tuple(calibrated_key(curves, c, focal_px, baseline_m, sigma_d, corr_u, off_axis) for c in cals)
    why = next((k.why for k in keys if k.why), "")
    top = max(keys, key=lambda k: k.scale_ratio)
    return top._replace(why=why, brackets=() if why else keys)


def _why(curves: pd.DataFrame, cal: CalibrationSigmas, r: dict, corr_u: float, off_axis: bool, twin: bool) -> str:
    """Why the curves ``curves`` (the default sets, or a :func:`set_view`) cannot answer a calibrated question of
    ratios ``r`` (:func:`calibration_ratios`); ``twin``: sigma_cx is answered by the twins, not its bound."""
    every, curves = curves, axis_view(curves, off_axis)
    q, n, s = r["f sigma_yaw/sigma_d"], 4 + len(cal.active), r["scale"]
    held = _memo(_calibrated_sets, curves)
    if held.empty:
        return "the curves hold no calibrated sets"
    if abs(corr_u) > 1e-12:
        return f"corr_u = {corr_u:g}: the calibrated curves are for corr_u = 0"
    if n not in set(held["input_dim"].unique()):
        return f"n = {n} inputs: the calibrated curves hold n in {sorted(set(held['input_dim'].unique()))}"
    scales = calibrated_scales(every, n, off_axis)
    s_top = float(scales[-1]) if scales[-1] > 0 else SCALE_INERT
    if s > s_top * (1 + 1e-9):
        return (f"sqrt((sigma_f/f)^2 + (sigma_b/b)^2) = {s:.3g}: the calibrated curves hold it up to {s_top:g}"
                + (" off the axis" if off_axis else ""))
    top = _top_yaw_ratio(held, n, s)
    if q > top * (1 + 1e-9) + 1e-12:  # tabulated ratios carry the rounding of their unit conversions
        return (f"f sigma_yaw / sigma_d = {q:.3g}: the calibrated curves hold it up to {top:g}"
                + (f" at this scale ratio ({s:.3g})" if top < float(held["yaw_ratio"].max()) * (1 - 1e-9) else ""))
    over = [f"{k} = {r[k]:.3g} > {b:g}" for k, b in CALIBRATION_BOUNDS.items()
            if r[k] > b * (1 + 1e-9) and not (twin and k == "sigma_cx/sigma_d")]
    if over:
        return "beyond the calibrated curves' bounds: " + ", ".join(over)
    return ""


def _calibrated_sets(curves: pd.DataFrame) -> pd.DataFrame:
    """The calibrated rows (input dimension above 4) of ``curves``."""
    return curves[dims_of(curves) > 4]


def _top_yaw_ratio(held: pd.DataFrame, n: int, s: float) -> float:
    """The largest yaw ratio the calibrated sets ``held`` of input dimension ``n`` tabulate at every scale ratio a
    lookup at ``s`` reads."""
    mine, tops = _memo(_yaw_tops, held, n)
    return float(min(tops[k] for k in scales_around(mine, s, f"n = {n}")))


def _yaw_tops(held: pd.DataFrame, n: int) -> tuple:
    """``(rows, {scale ratio: the largest yaw ratio tabulated there})`` of the calibrated sets of input dimension ``n``."""
    mine = own_table(held[held["input_dim"] == n])
    return mine, {float(k): float(v) for k, v in mine.groupby(scale_of(mine))["yaw_ratio"].max().items()}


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


def lateral_at(axis_offset: float, sigma_focal_px: float, sigma_px: float, corr_u: float = 0.0) -> bool:
    """:func:`lateral_off_axis` for one offset ``a`` and pixel noise of ``sigma_px`` (px) with the uL-uR correlation
    ``corr_u``: whether a point there takes the more cautious of the on- and off-axis scale sets."""
    return bool(lateral_off_axis(axis_offset, sigma_focal_px, pixel_covariance(np.array([sigma_px]), corr_u)[0]))
