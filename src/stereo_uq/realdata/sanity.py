"""Sanity of a user's dense disparity map before any statistics: a map in another convention than the
ground truth's is refused with its likely cause and fix, instead of being measured as if it were noise.

Each check compares the map with the truth where both exist: absurd magnitudes (a wrong byte-order flag in
a PFM header), negative disparities (the convention ``x_r = x + d``), values about 16 times the truth (the
fixed-point output of OpenCV's StereoBM and StereoSGBM), rows upside down (a PFM's rows run bottom to top),
and the right view's map given for the left's. A map whose median error is within ``SANE_MEDIAN_PX`` of the
truth passes without the convention checks (a matcher's errors, however heavy-tailed, are then measured).
"""

from __future__ import annotations

import numpy as np

__all__ = ["disparity_problem", "right_view_disparity", "SANE_MEDIAN_PX", "ABSURD_PX"]

#: A map whose median |error| against the truth is at most this is taken to be in the truth's convention.
SANE_MEDIAN_PX = 1.0
#: A finite disparity larger than this is a misread file, not a measurement.
ABSURD_PX = 1e5


def right_view_disparity(truth: np.ndarray) -> np.ndarray:
    """The right view's disparity map of a left-view map (``x_r = x - d``, the nearer surface where two land
    on one pixel); NaN where none lands."""
    H, W = truth.shape
    y, x = np.nonzero(np.isfinite(truth) & (truth > 0))
    d = truth[y, x]
    xr = np.rint(x - d).astype(np.int64)
    keep = (xr >= 0) & (xr < W)
    out = np.full(H * W, -np.inf)
    np.maximum.at(out, y[keep] * W + xr[keep], d[keep])
    out[~np.isfinite(out)] = np.nan
    return out.reshape(H, W)


def _median_abs(a: np.ndarray, b: np.ndarray) -> float:
    ok = np.isfinite(a) & np.isfinite(b)
    return float(np.median(np.abs(a[ok] - b[ok]))) if ok.sum() >= 10 else np.inf


def disparity_problem(mine: np.ndarray, truth: np.ndarray) -> str:
    """``""`` for a map in the truth's convention, else the likely cause and its fix (one line)."""
    both = np.isfinite(mine) & np.isfinite(truth) & (truth > 0)
    if both.sum() < 10:
        return ""  # nothing to compare: the caller says so
    m, t = mine[both], truth[both]
    big = float(np.abs(m).max())
    if big > ABSURD_PX:
        return (f"absurd magnitudes (largest |d| {big:.3g} px): a wrong byte-order flag in the PFM header (the "
                "sign of its scale: negative for little-endian data); rewrite it with the right sign")
    med = float(np.median(np.abs(m - t)))
    if med <= SANE_MEDIAN_PX:
        return ""
    if np.median(m) < 0 and float(np.median(np.abs(-m - t))) < 0.5 * med:
        return "negative disparities (the convention x_r = x + d): negate the map"
    ratio = float(np.median(m / t))
    if 14.0 <= ratio <= 18.0 and float(np.median(np.abs(m / 16 - t))) < 0.5 * med:
        return (f"values about {ratio:.3g} times the truth: fixed-point disparities (OpenCV's StereoBM and "
                "StereoSGBM return 16 d as int16); divide the map by 16")
    if _median_abs(mine[::-1], truth) < 0.5 * med:
        return "rows upside down (a PFM stores the bottom row first): flip the map vertically"
    if _median_abs(mine, right_view_disparity(truth)) < 0.5 * med:
        return "the right view's disparity map (left and right swapped): give the left view's map"
    return ""
