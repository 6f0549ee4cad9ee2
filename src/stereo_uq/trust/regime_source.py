"""Where a call of :func:`stereo_uq.triangulate_with_uncertainty` gets its regime table, point by point, and which
method each point gets.

A regime table (:func:`~stereo_uq.evaluation.thresholds.trust_thresholds` rows) is the pipeline's own
(``results/regime/thresholds.parquet``, or its DataFrame), or, by default, the curves shipped with the library
(:func:`~stereo_uq.trust.advice.shipped_regime`: a lookup, interpolated in the uL-uR correlation and, with
calibration uncertainty, in the yaw ratio ``f sigma_yaw / sigma_d``), and where those do not apply a quick Monte
Carlo sweep on the rig and noise given (:func:`quick_thresholds`, about 5-10 s, once per rig and noise in a process;
announced by a :class:`~stereo_uq.core.errors.SweepWarning`, or refused with ``allow_sweep=False``).

The table is chosen per point, not per batch: points share one when their uL-uR correlation agrees to 1e-6 and
their ``sigma_d`` to :data:`SIGMA_D_DIGITS` significant digits (the curves are far coarser than that); a group's
table is looked up at its points' median noise. With a yaw sigma, also by the point's place in the image: yaw's
disparity offset is ``f (1 + a^2) psi`` at ``a = (u_R - c_x) / f``, so a point off the axis meets the yaw of an
on-axis point ``1 + a^2`` times larger (the physics' invariant, checked against an off-axis Monte Carlo in the
tests); the factor is rounded up to :data:`YAW_FACTOR_STEP` (:func:`yaw_factors`), a cautious bin. With a
focal-length sigma, also by whether its error is a lateral error there (``|a| sigma_f`` above
:data:`~stereo_uq.trust.curves.LATERAL_ON_AXIS` of the pixels' lateral sigma): those points take the more cautious of
the on- and off-axis scale sets (a quick sweep, where the curves do not apply, is on the axis). A method
counts as trusted at ``d / sigma_d >= threshold_high``, the cautious end of its threshold's interval; where it was
trusted over the whole swept range, down to the smallest ``d / sigma_d`` swept.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np
import pandas as pd

from stereo_uq.core.errors import CurvesDoNotApplyError, SweepWarning
from stereo_uq.geometry.estimand import sigma_disparity_px
from stereo_uq.evaluation.thresholds import DEFAULT_LIMITS, NOWHERE, UNDEFINED, WHOLE_RANGE, trust_thresholds
from stereo_uq.pipeline.store import read_table
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.propagation.registry import COST_ORDER
from stereo_uq.trust.advice import shipped_regime
from stereo_uq.trust.curves import lateral_off_axis
from stereo_uq.trust.sweeps import sweep, sweep_ratios

__all__ = ["RegimeGroup", "trusted_from", "quick_thresholds", "regime_groups", "describe_sources",
           "choose_methods", "yaw_factors", "pitch_factors", "SIGMA_D_DIGITS", "YAW_FACTOR_STEP",
           "QUICK_SWEEP_RATIOS"]

#: Points with a yaw sigma share a table per ``1 + a^2`` rounded up to a multiple of this (dimensionless).
YAW_FACTOR_STEP = 0.05

#: Significant digits of ``sigma_d`` (px) to which points share a regime table.
SIGMA_D_DIGITS = 3
#: The ``d / sigma_d`` a quick sweep measures (24 points from 60 down to 3).
QUICK_SWEEP_RATIOS = (60.0, 3.0, 24)
_QUICK: dict = {}  # (focal, baseline, sigma, corr, calibration items) -> (table, seconds): once per process


@dataclass(frozen=True)
class RegimeGroup:
    """Points that share a regime table.

    Parameters
    ----------
    rows : ndarray of int or None
        Indices into the call's valid points (None: every one).
    table : pandas.DataFrame
        The regime table: thresholds in ``d / sigma_d`` (dimensionless).
    source : str
        Where it came from.
    """

    rows: np.ndarray | None
    table: pd.DataFrame
    source: str


def trusted_from(thresholds: pd.DataFrame, method: str, d_over_sigma_d) -> np.ndarray:
    """Where ``method`` is trusted, by the ``verdict`` row of a regime table.

    Parameters
    ----------
    thresholds : pandas.DataFrame
        A regime table (:func:`~stereo_uq.evaluation.thresholds.trust_thresholds` rows).
    method : str
        A propagator name of the table.
    d_over_sigma_d : array_like
        The points' disparity over its standard deviation (dimensionless).

    Returns
    -------
    ndarray of bool
        True where the method is trusted (see the module docstring).
    """
    v = thresholds[(thresholds["method"] == method) & (thresholds["criterion"] == "verdict")]
    if v.empty:
        raise ValueError(f"the regime table has no verdict for method {method!r}")
    r = v.iloc[0]
    x = np.asarray(d_over_sigma_d, dtype=float)
    if r["status"] == WHOLE_RANGE:
        return x >= r["range_min"]
    if r["status"] in (NOWHERE, UNDEFINED):
        return np.zeros(x.shape, bool)
    return x >= r["threshold_high"]


def quick_thresholds(focal_px: float, baseline_m: float, sigma_px: float, corr_u: float, calibration=(),
                     axis_offset: float = 0.0):
    """A quick sweep's regime table and how long it took, once per rig and noise in a process.

    Parameters
    ----------
    focal_px, baseline_m : float
        The rig: focal length in px, baseline in m.
    sigma_px : float
        The pixel noise's standard deviation, px.
    corr_u : float
        The uL-uR correlation.
    calibration : tuple
        The items of a calibration-sigma mapping: the sweep then draws a rig for every sample, and the
        Hellinger criterion judges by the ensemble's mixture density (:mod:`stereo_uq.groundtruth.ensemble`).
    axis_offset : float
        ``a = (u_R - c_x) / f`` of the sweep's points in the right image (dimensionless; 0: on the axis), where the
        yaw and the focal length's lateral error act as they do there.

    Returns
    -------
    table : pandas.DataFrame
    seconds : float
        The sweep's wall time (0 when it was already in this process's cache).
    """
    key = _quick_key(focal_px, baseline_m, sigma_px, corr_u, calibration, axis_offset)
    if key in _QUICK:
        return _QUICK[key][0], 0.0
    t0 = time.perf_counter()
    ratios = sweep_ratios(QUICK_SWEEP_RATIOS[:2], QUICK_SWEEP_RATIOS[2], sigma_disparity_px(sigma_px, corr_u))
    m = sweep(focal_px, baseline_m, sigma_px, ratios, corr_u, list(COST_ORDER),
              calibration=CalibrationSigmas.from_mapping(dict(calibration)), axis_offset=float(axis_offset))
    table = trust_thresholds(m, DEFAULT_LIMITS)
    _QUICK[key] = (table, time.perf_counter() - t0)
    return table, _QUICK[key][1]


def _quick_key(focal_px, baseline_m, sigma_px, corr_u, calibration, axis_offset=0.0) -> tuple:
    return float(focal_px), float(baseline_m), float(sigma_px), float(corr_u), tuple(calibration), float(axis_offset)


def _significant(x: np.ndarray, digits: int) -> np.ndarray:
    """``x`` (> 0) rounded to ``digits`` significant digits."""
    scale = 10.0 ** (digits - 1 - np.floor(np.log10(x)))
    return np.round(x * scale) / scale


def _noise_groups(cv: np.ndarray, sigma_d: np.ndarray) -> list[np.ndarray | None]:
    """The rows of ``(M, 4, 4)`` covariances that share a table (``[None]`` for one covariance)."""
    if cv.ndim == 2:
        return [None]
    corr = np.round(cv[:, 0, 2] / np.sqrt(cv[:, 0, 0] * cv[:, 2, 2]), 6)
    sd = _significant(sigma_d, SIGMA_D_DIGITS)
    if (corr == corr[0]).all() and (sd == sd[0]).all():  # the common case: one noise for every point, no sort
        return [None]
    _, inverse = np.unique(np.column_stack([corr, sd]), axis=0, return_inverse=True)
    order = np.argsort(inverse.ravel(), kind="stable")
    return np.split(order, np.cumsum(np.bincount(inverse.ravel()))[:-1])


#: The columns of a regime table that the choice reads.
TABLE_COLUMNS = ("method", "criterion", "status", "threshold", "threshold_high", "range_min")


def _checked_table(table: pd.DataFrame) -> pd.DataFrame:
    """A regime table given as a DataFrame, with the columns and the verdict rows of every method the choice reads."""
    missing = [c for c in TABLE_COLUMNS if c not in table.columns]
    if missing:
        raise ValueError(f"thresholds: a regime table (results/regime/thresholds.parquet) needs columns "
                         f"{list(TABLE_COLUMNS)}, missing {missing}")
    verdicts = set(table.loc[table["criterion"] == "verdict", "method"])
    if not set(COST_ORDER) <= verdicts:
        raise ValueError(f"thresholds: the regime table has no verdict row for {sorted(set(COST_ORDER) - verdicts)}")
    return table


def _rounded_up(x: np.ndarray) -> np.ndarray:
    """``x`` (>= 1) rounded up to a multiple of :data:`YAW_FACTOR_STEP`, a factor within 1 % above a multiple
    taken as that multiple."""
    return np.maximum(1.0, np.ceil(np.round((x - 0.01) / YAW_FACTOR_STEP, 9)) * YAW_FACTOR_STEP)


def yaw_factors(rig, pixels: np.ndarray) -> np.ndarray:
    """Per point, ``1 + a^2`` with ``a = (u_R - c_x) / f`` rounded up to :data:`YAW_FACTOR_STEP` (the factor by which
    yaw's disparity offset exceeds the axis'; dimensionless), for pixels ``(M, 4)`` in px. A factor within 1 %
    above a multiple is taken as that multiple (an on-axis point's right pixel sits ``d`` px off the axis: 1 +
    (d / f)^2 is 1 to far better than the curves resolve)."""
    a = _right_offsets(rig, pixels)
    return _rounded_up(1 + a * a)


def _right_offsets(rig, pixels: np.ndarray) -> np.ndarray:
    """Per point, ``a = (u_R - c_x) / f`` (dimensionless) for pixels ``(M, 4)`` in px: where the yaw's offset and the
    focal length's lateral error depend on the point's place in the image."""
    return (np.asarray(pixels, dtype=float)[:, 2] - rig.cx) / rig.focal_px


def pitch_factors(rig, pixels: np.ndarray) -> np.ndarray:
    """Per point, ``1 + c^2`` with ``c = (v_R - c_y) / f`` rounded up as :func:`yaw_factors`: the pitch's row offset
    is ``f (1 + c^2) phi``, so a point off the horizon meets an on-axis pitch that much larger (its bound in the
    calibrated curves is checked at it)."""
    c = (np.asarray(pixels, dtype=float)[:, 3] - rig.cy) / rig.focal_px
    return _rounded_up(1 + c * c)


def _split(rows, keys: np.ndarray) -> list:
    """``rows`` (None: all) split by the values of ``keys`` (one per row of the batch)."""
    idx = np.arange(keys.size) if rows is None else np.asarray(rows)
    k = keys[idx]
    if (k == k[0]).all():
        return [rows]
    return [idx[k == v] for v in np.unique(k)]


def regime_groups(thresholds, rig, cv: np.ndarray, cal, allow_sweep: bool = True, sigma_d=None,
                  pixels=None) -> list[RegimeGroup]:
    """The regime tables of a call's valid points and where each came from.

    Parameters
    ----------
    thresholds : str, path, pandas.DataFrame or None
        A regime table given (one for every point), a path to one, or None (the shipped curves, else a sweep).
    rig : RectifiedStereo
        The rectified rig.
    cv : ndarray (4, 4) or (M, 4, 4)
        The valid points' pixel covariances, px^2.
    cal : CalibrationSigmas
        The calibration uncertainty included.
    allow_sweep : bool
        Where the shipped curves do not apply: True runs a quick sweep (with a :class:`SweepWarning` naming
        why and its cost), False raises :class:`~stereo_uq.core.errors.CurvesDoNotApplyError`.
    sigma_d : float or ndarray (M,), optional
        ``rig.sigma_disparity(cv)``, px, where the caller has it already (computed here otherwise).
    pixels : ndarray (M, 4), optional
        The valid points' pixels, px: with a yaw (pitch) sigma each point's table is looked up at its own yaw
        (pitch) factor (:func:`yaw_factors`, :func:`pitch_factors`); without them, on the axis.

    Returns
    -------
    list of RegimeGroup
    """
    if isinstance(thresholds, pd.DataFrame):
        return [RegimeGroup(None, _checked_table(thresholds), "the regime table given")]
    if thresholds is not None:
        return [RegimeGroup(None, read_table(thresholds, "regime")[0], f"the pipeline's regime table {thresholds}")]
    sigma_d = np.atleast_1d(rig.sigma_disparity(cv) if sigma_d is None else sigma_d)
    out = []
    have = pixels is not None and len(pixels) > 0
    factors = yaw_factors(rig, pixels) if (have and cal.sigma_yaw_deg > 0) else None
    pitch = pitch_factors(rig, pixels) if (have and cal.sigma_pitch_deg > 0) else None
    lateral, offsets = None, (_right_offsets(rig, pixels) if have else None)
    if have and cal.sigma_focal_px > 0:  # the focal length's lateral error off the axis (LATERAL_ON_AXIS)
        lateral = lateral_off_axis(offsets, cal.sigma_focal_px, cv).astype(float)
    groups = _noise_groups(cv, sigma_d)
    for keys in (factors, pitch, lateral):
        if keys is not None:
            groups = [sub for rows in groups for sub in _split(rows, keys)]
    for rows in groups:
        c = cv if rows is None or cv.ndim == 2 else cv[rows]
        sig = float(np.median(np.sqrt(0.5 * (c[..., 0, 0] + c[..., 2, 2]))))
        corr = round(float(np.median(c[..., 0, 2] / np.sqrt(c[..., 0, 0] * c[..., 2, 2]))), 6)
        sd = float(np.median(sigma_d if rows is None or sigma_d.size == 1 else sigma_d[rows]))
        first = 0 if rows is None else rows[0]
        k = 1.0 if factors is None else float(factors[first])
        kp = 1.0 if pitch is None else float(pitch[first])
        cal_k = cal.offset_scaled(yaw=k, pitch=kp)
        off = lateral is not None and bool(lateral[first])
        table, source = shipped_regime(rig.focal_px, rig.baseline_m, sd, corr, cal_k, off_axis=off)
        if k != 1.0:
            source = f"{source}; off the axis, the yaw sigma x {k:.3g} (1 + a^2)"
        if kp != 1.0:
            source = f"{source}; off the horizon, the pitch sigma x {kp:.3g} (1 + c^2)"
        if table is None:
            if not allow_sweep:
                raise CurvesDoNotApplyError(source)
            # the sweep's points sit at the group's offset in the right image (its yaw factor's, rounded up; or, with
            # the focal length's lateral error alone, the group's median), where the yaw and f act as they do there
            a = (float(np.sqrt(k - 1.0)) if factors is not None else
                 float(np.median(np.abs(offsets if rows is None else offsets[rows]))) if off else 0.0)
            a = round(a, 3)
            cal_a = cal.offset_scaled(pitch=kp)
            items = sorted(cal_a.as_dict().items()) + ([("correlation", cal_a.correlation)] if cal_a.correlated else [])
            key = _quick_key(rig.focal_px, rig.baseline_m, float(f"{sig:.6g}"), corr, items, a)
            if key not in _QUICK:
                warnings.warn(f"the shipped curves do not apply ({source}): a quick Monte Carlo sweep on this rig and "
                              "noise runs instead, about 5-10 s (once per rig and noise in a process; pass "
                              "allow_sweep=False to raise instead, or thresholds= a regime table)", SweepWarning,
                              stacklevel=4)
            table, seconds = quick_thresholds(*key)
            at = f", its points at a = {a:g} in the right image" if a else ""
            source = f"a quick sweep on this rig and noise{at} ({seconds:.1f} s); outside the shipped curves: {source}"
        out.append(RegimeGroup(rows, table, source))
    return out


def describe_sources(groups: list[RegimeGroup]) -> str:
    """One line: the source of every point, or each source with its number of points."""
    if len(groups) == 1:
        return groups[0].source
    counts: dict[str, int] = {}
    for g in groups:
        counts[g.source] = counts.get(g.source, 0) + len(g.rows)
    if len(counts) == 1:
        return next(iter(counts))
    return f"per point, {len(counts)} sources: " + "; ".join(f"{s} ({n} point{'s' * (n != 1)})" for s, n in counts.items())


def choose_methods(method: str, groups: list[RegimeGroup], dsd: np.ndarray):
    """Per valid point: the method's code (its index in :data:`COST_ORDER`, ``len(COST_ORDER)`` for inverse
    depth), whether it is trusted, and each Cartesian method's trusted mask.

    Parameters
    ----------
    method : str
        ``"auto"`` (the cheapest trusted method; where none is, the one trusted furthest), ``"inverse_depth"``,
        or a name of :data:`COST_ORDER`.
    groups : list of RegimeGroup
    dsd : ndarray (M,)
        The valid points' ``d / sigma_d``.

    Returns
    -------
    code : ndarray (M,) int8
    trusted : ndarray (M,) bool
    trust : dict
        method -> (M,) bool.
    """
    M = dsd.size
    if len(groups) == 1:  # the common case: no per-group copies
        trust = {m: trusted_from(groups[0].table, m, dsd) for m in COST_ORDER}
    else:
        trust = {m: np.zeros(M, bool) for m in COST_ORDER}
        for g in groups:
            for m in COST_ORDER:
                trust[m][g.rows] = trusted_from(g.table, m, dsd[g.rows])
    if method == "inverse_depth":
        return np.full(M, len(COST_ORDER), dtype=np.int8), np.ones(M, bool), trust
    if method != "auto":
        return np.full(M, COST_ORDER.index(method), dtype=np.int8), trust[method], trust
    code = np.full(M, -1, dtype=np.int8)  # small integer codes: comparing a million strings costs more
    for j in reversed(range(len(COST_ORDER))):  # the cheapest trusted method wins
        code[trust[COST_ORDER[j]]] = j
    trusted = code >= 0
    for g in groups:
        v = g.table[g.table["criterion"] == "verdict"].set_index("method")
        defined = [m for m in COST_ORDER if v.loc[m, "status"] != UNDEFINED] or list(COST_ORDER[:1])  # linearisation
        furthest = COST_ORDER.index(min(defined, key=lambda m: v.loc[m, "threshold"]))
        if g.rows is None:
            code[~trusted] = furthest
        else:
            rows = g.rows[~trusted[g.rows]]
            code[rows] = furthest
    return code, trusted, trust
