"""The calibrated lookup's widening for its interpolation in the yaw and scale ratios
(:func:`widen_for_interpolation`), and the more cautious of two regime tables (:func:`cautious_thresholds`): the
off-axis answer, and the answer of several kinds of sets (:mod:`stereo_uq.trust.curves`).

Layer: trust.
"""
from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from stereo_uq.evaluation.thresholds import (CRITERIA, CROSSED, NOWHERE, TRUST_CRITERIA, UNDEFINED, WHOLE_RANGE,
                                            crossing, level_column)
from stereo_uq.trust.curve_interp import curve_arrays, dimension_view, numeric_columns
from stereo_uq.trust.curve_keys import calibrated_scales, scale_of, scales_around

__all__ = ["widen_for_interpolation", "cautious_thresholds"]


def widen_for_interpolation(thr: pd.DataFrame, curves: pd.DataFrame, coverage_min: float, hellinger_max: float,
                            level: float, yaw_ratio: float, input_dim: int, scale_ratio: float = 0.0,
                            off_axis: bool = False) -> pd.DataFrame:
    """The calibrated lookup's verdict intervals widened by the error of its interpolation in the yaw ratio and in
    the scale ratio (:func:`lookup_thresholds` applies it; ``thr`` is its table before): between tabulated values
    the curves are interpolated linearly (:func:`curves_at`); the quadratic through the *curves* at the three
    tabulated values nearest the query (pointwise in ``d / sigma_d``) says how far that can be off, and each crossed
    verdict's ``threshold_low``/``threshold_high`` move out by the gap between its threshold and the quadratic curves'
    (the curves, not the thresholds: a neighbour where the method is trusted over the whole range has curves but no
    threshold), for each key in turn (unchanged at a tabulated value, or with fewer than three);
    ``off_axis``: :func:`axis_view`."""
    mine = dimension_view(curves, "gaussian", input_dim, off_axis)[0]
    scales = scales_around(mine, scale_ratio, f"n = {input_dim}")
    # the yaw ratios tabulated at every scale ratio read
    yaw_grid = functools.reduce(np.intersect1d, [np.unique(mine.loc[scale_of(mine) == s, "yaw_ratio"].to_numpy(float))
                                                 for s in scales])
    at = lambda q, s: curve_arrays(curves, float(q), input_dim, float(s), off_axis)  # noqa: E731
    limits = {"coverage": coverage_min, "hellinger": hellinger_max}
    out = thr.copy()
    for grid, value, along in ((yaw_grid, yaw_ratio, lambda g: at(g, scale_ratio)),
                               (calibrated_scales(curves, input_dim, off_axis), scale_ratio, lambda g: at(yaw_ratio, g))):
        if grid.size < 3 or np.isclose(grid, value, rtol=0, atol=1e-9).any() or (grid.size and value == 0):
            continue
        near = np.sort(grid[np.argsort(np.abs(grid - value))[:3]])
        _widen_by_gap(out, _verdict_crossings(*_quadratic_curves([along(g) for g in near], near, value), level, limits))
    return out


def _verdict_crossings(template: pd.DataFrame, values: np.ndarray, valid: np.ndarray, level: float,
                       limits: dict) -> dict:
    """Per method, the verdict's threshold of the curves ``values`` (:func:`curve_arrays`' arrays; the largest
    crossing of the trust criteria, a criterion never violated counting at the range's end): what the widening
    compares, without the intervals."""
    cols = numeric_columns(template)
    column = {"coverage": cols.index(level_column(level))}
    column.update({c: cols.index(CRITERIA[c][0]) for c in TRUST_CRITERIA if c != "coverage"})
    method = template["method"].to_numpy()
    x_all = template["d_over_sigma_d"].to_numpy(dtype=float)
    out = {}
    for m in pd.unique(method):
        rows = method == m
        x, ok = x_all[rows], valid[rows]
        ks = []
        for crit in TRUST_CRITERIA:
            bad = CRITERIA[crit][2]
            y = np.where(ok, values[rows, column[crit]], 0.0 if bad == "below" else np.inf)
            ks.append(crossing(x, y, limits[crit], bad))
        out[m] = max(ks)
    return out


def _quadratic_curves(frames: list, near: np.ndarray, value: float) -> tuple:
    """The curves ``frames`` (:func:`curve_arrays`' arrays, tabulated at ``near``; every one ordered by method,
    variant and ``d / sigma_d``) interpolated by the quadratic through them at ``value`` (Lagrange weights on every
    coverage and Hellinger column; standard errors by the largest): ``(template, values, valid)``."""
    w = [np.prod([(value - near[j]) / (near[i] - near[j]) for j in range(3) if j != i]) for i in range(3)]
    se = np.array([c.endswith("_se") for c in numeric_columns(frames[0][0])])
    vals = [f[1] for f in frames]
    out = np.where(se, np.maximum.reduce(vals), sum(wi * v for wi, v in zip(w, vals)))
    return frames[0][0], out, np.logical_and.reduce([f[2] for f in frames])


def _widen_by_gap(out: pd.DataFrame, other: dict) -> None:
    """Move each crossed verdict's interval of ``out`` (in place) out by the gap between its threshold and the one of
    ``other`` (method -> threshold, :func:`_verdict_crossings`)."""
    k = np.array([other.get(m, np.nan) for m in out["method"].to_numpy()], dtype=float)
    rows = ((out["criterion"] == "verdict") & (out["status"] == CROSSED)).to_numpy() & np.isfinite(k)
    if not rows.any():
        return
    gap = np.abs(k[rows] - out["threshold"].to_numpy(dtype=float)[rows])
    for col, sign in (("threshold_low", -1.0), ("threshold_high", 1.0)):
        v = out[col].to_numpy(dtype=float).copy()
        v[rows] += sign * gap
        out[col] = v


def cautious_thresholds(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    """Per method and criterion the more cautious of two regime tables (rows of
    :func:`~stereo_uq.evaluation.thresholds.trust_thresholds`; the same methods): the larger threshold ``k`` (a method
    trusted nowhere or undefined counts as infinite, one trusted over the whole range as its range's end), with the
    span of both intervals, ``[min(low), max(high)]``, where both are crossed: the answer where the truth lies between
    the two tables, not clearly at either (the off-axis lookup, :data:`LATERAL_ON_AXIS`; sigma_cx between its bound
    and the twin sets', :data:`CALIBRATION_BOUNDS`)."""

    def k(t):
        status = t["status"].to_numpy(dtype=object)
        k = np.where(status == WHOLE_RANGE, t["range_min"].to_numpy(dtype=float), t["threshold"].to_numpy(dtype=float))
        return np.where(np.isin(status, (NOWHERE, UNDEFINED)), np.inf, k)

    where = {km: i for i, km in enumerate(zip(b["method"].to_numpy(), b["criterion"].to_numpy()))}
    keys = list(zip(a["method"].to_numpy(), a["criterion"].to_numpy()))
    lacking = [km for km in keys if km not in where]
    if lacking:
        raise KeyError(f"cautious_thresholds: the second table lacks {lacking}")
    o = b.iloc[[where[km] for km in keys]]
    o.index = a.index
    take = k(o) > k(a)
    out = a.copy()
    if take.any():  # the rows of o where it is the more cautious (one concat and one take: these tables are small)
        common = [c for c in a.columns if c in o.columns]
        both_rows = pd.concat([a[common], o[common]], ignore_index=True)
        picked = both_rows.iloc[np.where(take, np.arange(len(a)) + len(a), np.arange(len(a)))]
        picked.index = a.index
        out = picked if len(common) == len(a.columns) else out.assign(**{c: picked[c] for c in common})
    both = ((a["status"] == CROSSED) & (o["status"] == CROSSED)).to_numpy()
    if both.any():
        lo, hi = out["threshold_low"].to_numpy(dtype=float).copy(), out["threshold_high"].to_numpy(dtype=float).copy()
        lo[both] = np.minimum(a["threshold_low"].to_numpy(dtype=float), o["threshold_low"].to_numpy(dtype=float))[both]
        hi[both] = np.maximum(a["threshold_high"].to_numpy(dtype=float), o["threshold_high"].to_numpy(dtype=float))[both]
        out["threshold_low"], out["threshold_high"] = lo, hi
    return out
