"""The shipped curves at one key (:func:`curves_at`): interpolation in the uL-uR correlation, the yaw ratio and the
scale ratio between tabulated curve sets (:mod:`stereo_uq.trust.curves` documents the keys), memoised by the
identity of the curves table.

Layer: trust.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.core.grid import same_grid
from stereo_uq.trust.curve_keys import axis_view, dims_of, scale_of, scales_around
from stereo_uq.trust.curve_memo import _memo

__all__ = ["curves_at", "curve_arrays", "calibrated_rows", "dimension_view", "numeric_columns"]


def curves_at(curves: pd.DataFrame, corr_u: float = 0.0, noise_model: str = "gaussian", yaw_ratio: float = 0.0,
              input_dim: int = 4, scale_ratio: float = 0.0, off_axis: bool = False) -> pd.DataFrame:
    """The curves of one noise model at one ``corr_u`` (pixel noise alone, ``input_dim = 4``) or, for a calibrated
    input of ``input_dim`` dimensions, at one yaw ratio ``f sigma_psi / sigma_d`` and one scale ratio
    ``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)`` (Gaussian, ``corr_u = 0``): a tabulated one, or linear interpolation
    between the two neighbouring tabulated values (every column of coverage, Hellinger and their standard errors;
    the grids share their ``d / sigma_d``): in the yaw ratio along each tabulated scale ratio, then between the two
    scale ratios around ``scale_ratio``; ``off_axis``: the scale sets measured off the axis (:func:`axis_view`).
    Outside the tabulated range, an error saying the range."""
    if int(input_dim) == 4:
        return _memo(_pixel_only_at, curves, float(corr_u), noise_model, bool(off_axis)).copy()
    if corr_u != 0.0:
        raise ValueError(f"the calibrated curves are of Gaussian noise at corr_u = 0, not n = {input_dim} at "
                         f"corr_u = {corr_u:g}")
    template, values, valid, yaw, scale = curve_arrays(curves, yaw_ratio, input_dim, scale_ratio, off_axis, noise_model)
    return _table(template, values, valid, yaw_ratio=yaw, scale_ratio=scale)


def _pixel_only_at(curves, corr_u, noise_model, off_axis) -> pd.DataFrame:
    g, dims = _noise_rows(curves, noise_model, off_axis)
    return _between(g[dims == 4], "corr_u", corr_u, noise_model)


def curve_arrays(curves: pd.DataFrame, yaw_ratio: float, input_dim: int, scale_ratio: float, off_axis: bool = False,
                 noise_model: str = "gaussian") -> tuple:
    """:func:`curves_at` of a calibrated input as arrays (memoised; shared, do not modify them): ``(template, values,
    valid, yaw_ratio, scale_ratio)``, the tabulated set whose other columns the answer takes, its coverage and
    Hellinger columns (:func:`_numeric_block`'s order), ``method_valid``, and the keys (:func:`_table` makes the
    table; the widening of :mod:`stereo_uq.trust.curve_widen` reads the arrays)."""
    return _memo(_curve_arrays, curves, noise_model, float(yaw_ratio), int(input_dim), float(scale_ratio),
                 bool(off_axis))


def _curve_arrays(curves, noise_model, yaw_ratio, input_dim, scale_ratio, off_axis) -> tuple:
    g, _ = dimension_view(curves, noise_model, input_dim, off_axis)
    at = [_along(_memo(_scale_row, curves, noise_model, input_dim, float(s), off_axis), "yaw_ratio", yaw_ratio,
                 f"{noise_model} at n = {input_dim}, scale ratio {s:g}") + (float(s),)
          for s in scales_around(g, scale_ratio, f"{noise_model} at n = {input_dim}")]
    if len(at) == 1:
        return at[0]
    near = _bracket(np.array([a[-1] for a in at]), "scale_ratio", scale_ratio, f"{noise_model} at n = {input_dim}")
    if isinstance(near, float):
        return at[[a[-1] for a in at].index(near)]
    (lo, a, valid_lo, yaw, _), (hi, b, valid_hi, *_), w = *at, near[2]
    _same_sets(lo, hi, "scale_ratio")
    return lo, (1 - w) * a + w * b, valid_lo & valid_hi, yaw, float(scale_ratio)


def _along(g: pd.DataFrame, key: str, value: float, what: str) -> tuple:
    """The curves ``g``, which differ only in the key column ``key``, at ``value`` of it, as arrays: ``(template,
    values, valid, key_value)``, the tabulated set the answer takes its other columns from, its coverage and Hellinger
    columns (:func:`_numeric_block`) at ``value`` (a tabulated set's own, or linear between the two around it),
    ``method_valid`` and the key's value it holds (:func:`_table` makes the table: a calibrated lookup interpolates in
    the yaw and then in the scale ratio, and builds one table at the end)."""
    near = _bracket(_memo(_key_grid, g, key), key, value, what)
    if isinstance(near, float):
        t = _memo(_tabulated_set, g, key, near)
        return t, _memo(_numeric_block, t)[1], t["method_valid"].to_numpy(), near
    lo, hi, w = near
    lo, hi = (_memo(_tabulated_set, g, key, k) for k in (lo, hi))
    _same_sets(lo, hi, key)
    a, b = (_memo(_numeric_block, t)[1] for t in (lo, hi))
    return lo, (1 - w) * a + w * b, lo["method_valid"].to_numpy() & hi["method_valid"].to_numpy(), float(value)


def numeric_columns(template: pd.DataFrame) -> list:
    """The coverage and Hellinger columns an interpolation weighs, in the order of :func:`curve_arrays`' values."""
    return _memo(_numeric_block, template)[0]


def _table(template: pd.DataFrame, values: np.ndarray, valid: np.ndarray, **keys: float) -> pd.DataFrame:
    """The table of :func:`_along`'s arrays: a copy of the template with copies of them (the arrays are memoised, and
    a caller may change its table) and the key columns ``keys`` set."""
    out = template.copy()
    out[numeric_columns(template)] = np.array(values, dtype=float, copy=True)
    out["method_valid"] = np.array(valid, dtype=bool, copy=True)
    for key, v in keys.items():
        out[key] = v
    return out


def _noise_rows(curves, noise_model, off_axis) -> tuple[pd.DataFrame, np.ndarray]:
    """The rows of one noise model (on or off the axis, :func:`axis_view`) and their input dimensions; an error
    naming the models held where there are none."""
    g = axis_view(curves, off_axis)
    g = g[g["noise_model"] == noise_model]
    if g.empty:
        raise ValueError(f"the curves hold no noise model {noise_model!r}; they hold "
                         f"{sorted(set(curves['noise_model'].unique()))}")
    return g, dims_of(g)


def dimension_view(curves: pd.DataFrame, noise_model: str, input_dim: int, off_axis: bool = False):
    """``(calibrated rows of input_dim, pixel-only rows at corr_u = 0)`` of one noise model, on or off the axis
    (memoised on the package's own tables; the frames are shared: do not modify them)."""
    return _memo(_dimension_view, curves, noise_model, int(input_dim), bool(off_axis))


def _dimension_view(curves, noise_model, input_dim, off_axis):
    g, dims = _noise_rows(curves, noise_model, off_axis)
    mine = g[(dims == input_dim) & (g["corr_u"] == 0.0)]
    if mine.empty:
        raise ValueError(f"the calibrated curves hold input dimensions {sorted(set(dims[dims > 4].tolist()))} of "
                         f"Gaussian noise at corr_u = 0, not n = {input_dim}")
    return mine, g[(dims == 4) & (g["corr_u"] == 0.0)]


def _scale_row(curves, noise_model, input_dim, s, off_axis) -> pd.DataFrame:
    """The calibrated curves of one input dimension and scale ratio (at 0, the inert dimensions' rows of the methods
    that do not depend on ``n`` from the pixel-only curves), sorted by yaw ratio, method, variant and ``d / sigma_d``
    (``attrs["sorted_within"]``: :func:`_between` then takes each yaw ratio's rows without sorting them)."""
    g, pixel_only = dimension_view(curves, noise_model, input_dim, off_axis)
    row = g[scale_of(g) == s]
    if s == 0.0:
        row = _inert_as_pixel_only(row, pixel_only, input_dim)
    order = np.lexsort((row["d_over_sigma_d"].to_numpy(dtype=float), row["variant"].to_numpy(dtype=str),
                        row["method"].to_numpy(dtype=str), row["yaw_ratio"].to_numpy(dtype=float)))
    row = row.iloc[order].reset_index(drop=True)
    row.attrs["sorted_within"] = "yaw_ratio"
    return row


def _inert_as_pixel_only(g: pd.DataFrame, pixel_only: pd.DataFrame, input_dim: int) -> pd.DataFrame:
    """The calibrated curves ``g`` of one input dimension with the rows of yaw ratio 0 of every method that does not
    depend on ``n`` (not a sigma-point method) taken from the pixel-only curves: there the Monte Carlo draws no rig,
    the inert parameters change no such method's Gaussian, and the pixel-only curves measured the same quantity
    with more samples (issue 36: the smaller run stood in for them, 2 sigma off at the crossing)."""
    from stereo_uq.propagation.registry import SIGMA_POINT_METHODS

    zero = g["yaw_ratio"] == 0.0
    swap = zero & ~g["method"].isin(SIGMA_POINT_METHODS)
    if not swap.any() or pixel_only.empty:
        return g
    order = ["method", "variant", "d_over_sigma_d"]
    old = g[swap].sort_values(order, kind="stable").reset_index(drop=True)
    new = pixel_only[pixel_only["method"].isin(set(old["method"]))].sort_values(order, kind="stable")
    new = new.reset_index(drop=True)
    if not (old[["method", "variant"]].equals(new[["method", "variant"]])
            and same_grid(old["d_over_sigma_d"], new["d_over_sigma_d"])):
        return g  # not the same grid: keep the calibrated rows
    new = new.assign(input_dim=input_dim, yaw_ratio=0.0, d_over_sigma_d=old["d_over_sigma_d"].to_numpy())
    return pd.concat([g[~swap], new[g.columns]], ignore_index=True)


def _between(g: pd.DataFrame, key: str, value: float, what: str) -> pd.DataFrame:
    """:func:`curves_at` along one key column (``corr_u``) of curves ``g`` that differ only in it."""
    template, values, valid, at = _along(g, key, value, what)
    return _table(template, values, valid, **{key: at})


def _key_grid(g: pd.DataFrame, key: str) -> np.ndarray:
    """The tabulated values of ``key`` in ``g``, sorted (memoised: shared, do not modify it)."""
    return np.unique(g[key].to_numpy(dtype=float))


def _bracket(grid: np.ndarray, key: str, value: float, what: str):
    """Where ``value`` lies on the tabulated ``grid`` (sorted) of ``key``: a tabulated value it equals (a float, the
    grid's own), or ``(low, high, w)``, the two around it and the weight of the high one; an error saying the range
    outside it."""
    tol = 1e-9 * max(1.0, abs(grid[-1]))  # tabulated keys carry the rounding of their unit conversions
    if not grid[0] - tol <= value <= grid[-1] + tol:
        raise ValueError(f"{key} = {value:g} is outside the curves' range [{grid[0]:g}, {grid[-1]:g}] for {what}")
    j = int(np.clip(np.searchsorted(grid, value), 1, max(grid.size - 1, 1)))
    if grid.size == 1 or np.isclose(value, grid[j - 1]) or np.isclose(value, grid[min(j, grid.size - 1)]):
        return float(grid[np.argmin(np.abs(grid - value))])
    return float(grid[j - 1]), float(grid[j]), (value - grid[j - 1]) / (grid[j] - grid[j - 1])


def _same_sets(lo: pd.DataFrame, hi: pd.DataFrame, key: str) -> None:
    """An error unless neighbouring tabulated sets hold the same methods, variants and ``d / sigma_d`` grid."""
    (m_lo, v_lo, d_lo), (m_hi, v_hi, d_hi) = (_memo(_set_signature, t) for t in (lo, hi))
    if not (m_lo == m_hi and v_lo == v_hi and same_grid(d_lo, d_hi)):  # within GRID_RTOL: parts may come from two hosts
        raise ValueError(f"the curves of neighbouring {key} do not share their d/sigma_d grid")


def _set_signature(t: pd.DataFrame) -> tuple:
    """``(methods, variants, d / sigma_d)`` of a tabulated set, row by row: what neighbouring sets must share."""
    return (tuple(t["method"].to_numpy()), tuple(t["variant"].to_numpy()), t["d_over_sigma_d"].to_numpy(dtype=float))


def _tabulated_set(g: pd.DataFrame, key: str, value: float) -> pd.DataFrame:
    """The rows of ``g`` at one tabulated ``key`` value, ordered (:func:`_sorted_set`)."""
    return _sorted_set(g, g[key].to_numpy(dtype=float) == value, g.attrs.get("sorted_within") == key)


def _numeric_block(t: pd.DataFrame) -> tuple:
    """``(columns, values)``: the coverage and Hellinger columns of ``t`` that an interpolation weighs."""
    cols = [c for c in t.columns if c.startswith(("coverage_", "hellinger_exact"))]
    return cols, t[cols].to_numpy(dtype=float)


def _sorted_set(g: pd.DataFrame, mask: np.ndarray, presorted: bool = False) -> pd.DataFrame:
    """The rows ``mask`` of ``g`` in the order (method, variant, d/sigma_d), renumbered (``presorted``: they are)."""
    sub = g.iloc[np.flatnonzero(mask)]
    if presorted:
        out = sub.reset_index(drop=True)
        out.attrs.pop("sorted_within", None)
        return out
    order = np.lexsort((sub["d_over_sigma_d"].to_numpy(dtype=float), sub["variant"].to_numpy(dtype=str),
                        sub["method"].to_numpy(dtype=str)))
    return sub.iloc[order].reset_index(drop=True)


def calibrated_rows(curves: pd.DataFrame, input_dim: int, noise_model: str) -> pd.DataFrame:
    """The rows a calibrated lookup of ``input_dim`` can read: that dimension's, and the pixel-only ones (at
    ``corr_u = 0``) the inert dimensions stand in for."""
    keep = np.isin(dims_of(curves), (4, input_dim)) & (curves["corr_u"].to_numpy() == 0.0) & (
        curves["noise_model"].to_numpy() == noise_model)
    return curves[keep] if not keep.all() else curves
