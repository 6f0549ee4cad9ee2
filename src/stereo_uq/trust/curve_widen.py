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
from stereo_uq.trust.curve_interp import curves_at, dimension_view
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
    at = lambda q, s: curves_at(curves, 0.0, "gaussian", float(q), input_dim, float(s), off_axis)  # noqa: E731
    limits = {"coverage": coverage_min, "hellinger": hellinger_max}
    out = thr.copy()
    for grid, value, along in ((yaw_grid, yaw_ratio, lambda g: at(g, scale_ratio)),
                               (calibrated_scales(curves, input_dim, off_axis), scale_ratio, lambda g: at(yaw_ratio, g))):
        if grid.size < 3 or np.isclose(grid, value, rtol=0, atol=1e-9).any() or (grid.size and value == 0):
            continue
        near = np.sort(grid[np.argsort(np.abs(grid - value))[:3]])
        quad = _quadratic_curves([along(g) for g in near], near, value)
        _widen_by_gap(out, _verdict_crossings(quad.assign(coverage=quad[level_column(level)]), limits))
    return out


def _verdict_crossings(m: pd.DataFrame, limits: dict) -> dict:
    """Per method, the verdict's threshold of curves ``m`` (the largest crossing of the trust criteria, a criterion
    never violated counting at the range's end): what the widening compares, without the intervals."""
    out = {}
    for method, g in m.groupby("method", sort=False):
        x = g["d_over_sigma_d"].to_numpy(dtype=float)
        valid = g["method_valid"].to_numpy()
        ks = []
        for crit in TRUST_CRITERIA:
            col, _, bad, _ = CRITERIA[crit]
            y = np.where(valid, g[col].to_numpy(dtype=float), 0.0 if bad == "below" else np.inf)
            ks.append(crossing(x, y, limits[crit], bad))
        out[method] = max(ks)
    return out


def _quadratic_curves(frames: list, near: np.ndarray, value: float) -> pd.DataFrame:
    """The curves ``frames`` (tabulated at ``near``; :func:`curves_at` orders every one by method, variant and
    ``d / sigma_d``) interpolated by the quadratic through them at ``value`` (Lagrange weights on every coverage and
    Hellinger column; standard errors by the largest)."""
    w = [np.prod([(value - near[j]) / (near[i] - near[j]) for j in range(3) if j != i]) for i in range(3)]
    out = frames[0].copy()
    for c in [c for c in out.columns if c.startswith(("coverage_", "hellinger_exact"))]:
        if c.endswith("_se"):
            out[c] = np.maximum.reduce([f[c].to_numpy() for f in frames])
        else:
            out[c] = sum(wi * f[c].to_numpy() for wi, f in zip(w, frames))
    out["method_valid"] = np.logical_and.reduce([f["method_valid"].to_numpy() for f in frames])
    return out


def _widen_by_gap(out: pd.DataFrame, other: dict) -> None:
    """Move each crossed verdict's interval of ``out`` (in place) out by the gap between its threshold and the one of
    ``other`` (method -> threshold, :func:`_verdict_crossings`)."""
    for i in out.index[(out["criterion"] == "verdict") & (out["status"] == CROSSED)]:
        k = other.get(out.at[i, "method"], np.nan)
        if not np.isfinite(k):
            continue
        gap = abs(float(k) - float(out.at[i, "threshold"]))
        out.at[i, "threshold_low"] = float(out.at[i, "threshold_low"]) - gap
        out.at[i, "threshold_high"] = float(out.at[i, "threshold_high"]) + gap


def cautious_thresholds(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    """Per method and criterion the more cautious of two regime tables (rows of
    :func:`~stereo_uq.evaluation.thresholds.trust_thresholds`; the same methods): the larger threshold ``k`` (a method
    trusted nowhere or undefined counts as infinite, one trusted over the whole range as its range's end), with the
    span of both intervals, ``[min(low), max(high)]``, where both are crossed: the answer where the truth lies between
    the two tables, not clearly at either (the off-axis lookup, :data:`LATERAL_ON_AXIS`; sigma_cx between its bound
    and the twin sets', :data:`CALIBRATION_BOUNDS`)."""

    def k(r):
        if r["status"] in (NOWHERE, UNDEFINED):
            return np.inf
        return float(r["range_min"]) if r["status"] == WHOLE_RANGE else float(r["threshold"])

    bi = b.set_index(["method", "criterion"])
    out = a.copy()
    for i, r in a.iterrows():
        o = bi.loc[(r["method"], r["criterion"])]
        if k(o) > k(r):
            for c in out.columns:
                if c in o.index:
                    out.at[i, c] = o[c]
        if r["status"] == CROSSED and o["status"] == CROSSED:
            out.at[i, "threshold_low"] = min(float(r["threshold_low"]), float(o["threshold_low"]))
            out.at[i, "threshold_high"] = max(float(r["threshold_high"]), float(o["threshold_high"]))
    return out
