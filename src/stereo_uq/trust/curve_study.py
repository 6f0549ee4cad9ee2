"""The curve study: the trust curves measured (:func:`measure_curves`, from :mod:`stereo_uq.trust.curve_measure`) and
what the lookup ignores bounded (:func:`invariance_table`); :mod:`stereo_uq.trust.curves` looks the shipped ones
up."""
from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.core.grid import grid_index
from stereo_uq.evaluation.thresholds import CROSSED, TRUST_CRITERIA
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, sigma_disparity_px
from stereo_uq.trust.curve_measure import CURVE_RIG, INERT_SIGMAS, inert_added, measure_curves
from stereo_uq.trust.curve_keys import baseline_sets, cx_twins, dims_of, scale_of
from stereo_uq.trust.curves import CALIBRATION_BOUNDS, curves_at, kind_view, lookup_thresholds

__all__ = ["measure_curves", "threshold_shifts", "invariance_table", "INVARIANCE_LIMITS", "INERT_SIGMAS", "inert_added"]

#: Limits at which :func:`threshold_shifts` compares thresholds (the ``threshold_vs_limit`` figure's range
#: and the defaults): pairs (coverage_min, hellinger_max).
INVARIANCE_LIMITS = ((0.8, 0.3), (0.9, 0.1), (0.94, 0.05))


def threshold_shifts(base: pd.DataFrame, other: pd.DataFrame, quantity: str, value: float, treatment: str,
                     level: float = 0.95) -> pd.DataFrame:
    """How far each trust criterion's threshold ``k`` moves from the curves ``base`` to ``other`` (both of one
    noise model and ``corr_u``, on one ``d / sigma_d`` grid), at each pair of :data:`INVARIANCE_LIMITS`:
    rows of table ``regime_invariance`` (``shift_rel = k / k_base - 1``; ``interval_rel``: half the combined
    width of the two thresholds' intervals over ``k_base``, what Monte Carlo noise alone moves them by).
    A threshold that is not crossed in both (trusted over the whole range, or nowhere) has NaN shifts."""
    def one_set(curves):
        cols = [c for c in ("noise_model", "corr_u", "yaw_ratio", "input_dim", "scale_ratio") if c in curves]
        keys = curves[cols].drop_duplicates()
        if len(keys) != 1:
            raise ValueError(f"threshold_shifts compares single curve sets, got {len(keys)}")
        r = keys.iloc[0]
        return {"noise_model": r["noise_model"], "corr_u": float(r["corr_u"]),
                "yaw_ratio": float(r.get("yaw_ratio", 0.0)), "input_dim": int(r.get("input_dim", 4)),
                "scale_ratio": float(r.get("scale_ratio", 0.0))}

    rows = []
    for cmin, hmax in INVARIANCE_LIMITS:
        a = lookup_thresholds(base, cmin, hmax, level, **one_set(base)).set_index(["method", "criterion"])
        b = lookup_thresholds(other, cmin, hmax, level, **one_set(other)).set_index(["method", "criterion"])
        for (method, crit), ra in a.iterrows():
            if crit not in TRUST_CRITERIA:
                continue
            rb = b.loc[(method, crit)]
            both = ra["status"] == CROSSED and rb["status"] == CROSSED
            half = 0.5 * np.hypot(ra["threshold_high"] - ra["threshold_low"], rb["threshold_high"] - rb["threshold_low"])
            rows.append({"quantity": quantity, "treatment": treatment, "method": method, "criterion": crit,
                         "value": float(value), "limit": float(ra["limit"]),
                         "k_base": ra["threshold"] if both else np.nan, "k": rb["threshold"] if both else np.nan,
                         "shift_rel": rb["threshold"] / ra["threshold"] - 1 if both else np.nan,
                         "interval_rel": half / ra["threshold"] if both else np.nan})
    return pd.DataFrame(rows)


def invariance_table(curves: pd.DataFrame, ratios, samples: int, seed: int, d_min_px: float = DEFAULT_D_MIN_PX,
                     level: float = 0.95) -> pd.DataFrame:
    """Table ``regime_invariance``: the thresholds' shifts (:func:`threshold_shifts`) against the Gaussian
    uncorrelated curves of ``curves`` for every quantity the lookup ignores or tabulates:

    - ``corr_v`` (0.9) and ``sigma_v/sigma_u`` (0.5, 2): exactly irrelevant (module docstring), measured on
      ``ratios`` with ``samples`` as a check;
    - ``d_min/sigma_d`` = 1 (the largest the lookup accepts): bounded, measured;
    - ``seed``: the same curves from another seed, the Monte Carlo floor every shift is to be read against;
    - ``corr_u`` and each noise model: tabulated (from ``curves`` itself);
    - sigma_cx at each cx ratio of the twin sets: tabulated (from ``curves``; n = 5, no yaw or scale);
    - the calibration the calibrated curves answer for within bounds (:data:`stereo_uq.trust.curves.CALIBRATION_BOUNDS`):
      measured at the bounds (:func:`_calibration_bounds`) where ``curves`` holds the calibrated sets.
    """
    base = curves_at(curves, 0.0, "gaussian")
    out = []
    measured = (("corr_v", 0.9, "exact (in distribution)", dict(corr_v=0.9)),
                ("sigma_v/sigma_u", 0.5, "exact", dict(v_scale=0.5)),
                ("sigma_v/sigma_u", 2.0, "exact", dict(v_scale=2.0)),
                ("d_min/sigma_d", 1.0, "bounded", dict(sigma_px=d_min_px / 1.0 / np.sqrt(2))),
                ("seed", np.nan, "Monte Carlo floor", dict()))
    ref = measure_curves(ratios, samples, seed, d_min_px=d_min_px, stream="regime_invariance")
    for quantity, value, treatment, kw in measured:
        other = measure_curves(ratios, samples, seed + 1 if quantity == "seed" else seed, d_min_px=d_min_px,
                               stream="regime_invariance", **kw)
        out.append(threshold_shifts(ref, other, quantity, value, treatment, level))
    for c in sorted(set(curves.loc[curves["noise_model"] == "gaussian", "corr_u"]) - {0.0}):
        out.append(threshold_shifts(base, curves_at(curves, c, "gaussian"), "corr_u", c, "tabulated", level))
    for key in sorted(set(curves["noise_model"]) - {"gaussian"}):
        out.append(threshold_shifts(base, curves_at(curves, 0.0, key), f"noise_model={key}", np.nan, "tabulated",
                                    level))
    for quantity, value, kind, n, sc in _other_kinds(curves):  # what the other kinds of sets tabulate
        out.append(threshold_shifts(curves_at(curves, 0.0, "gaussian", 0.0, n, sc),
                                    curves_at(kind_view(curves, *kind), 0.0, "gaussian", 0.0, n, sc), quantity, value,
                                    "tabulated", level))
    for quantity, value, sigmas, q, n, sc in _calibration_bounds(curves):
        try:  # the calibrated curves this run holds at (q, sc, n); without them the lookup has none to bound either
            ref_cal = curves_at(curves, 0.0, "gaussian", q, n, sc)
        except ValueError:
            continue
        # every other point of the grid: the ensemble's density is dear, and both sides share the coarser grid
        other = measure_curves(np.asarray(ratios)[::2], samples, seed, d_min_px=d_min_px, stream="regime_invariance",
                               calibration=sigmas, yaw_ratio=q, input_dims=[n])
        # keyed by index into the curves' grid, not by float equality: the shipped curves were computed on
        # another machine, whose geomspace may differ in the last bit (stereo_uq.core.grid)
        grid = np.unique(ref_cal["d_over_sigma_d"].to_numpy(dtype=float))
        try:
            on = grid[grid_index(np.unique(other["d_over_sigma_d"].to_numpy(dtype=float)), grid, what="d/sigma_d")]
        except ValueError as exc:
            raise ValueError(f"the calibrated invariance rows' grid is not a subset of the curves' grid: {exc}") from None
        ref_cal = ref_cal[ref_cal["d_over_sigma_d"].isin(on)]
        if len(ref_cal) != len(other):
            raise ValueError("the calibrated invariance rows' grid is not a subset of the curves' grid")
        out.append(threshold_shifts(ref_cal, other, quantity, value, "bounded", level))
    return pd.concat(out, ignore_index=True)


def _other_kinds(curves: pd.DataFrame):
    """The invariance table's rows of the other kinds of calibrated sets (:func:`stereo_uq.trust.curves.kind_view`),
    each against the default sets at the same key: ``(quantity, value, (cx_ratio, baseline), input_dim, scale_ratio)``
    of the cx twins (n = 5, no yaw or scale) and of the sets that draw the baseline (n = 5, the largest scale ratio)."""
    rows = [("sigma_cx/sigma_d, twin sets", float(c), (float(c), False), 5, 0.0) for c in cx_twins(curves)]
    b = baseline_sets(curves)
    if b.any():
        top = float(scale_of(curves)[b].max())
        rows.append(("sigma_b/b for sigma_f/f", top, (0.0, True), 5, top))
    return rows


def _calibration_bounds(curves: pd.DataFrame):
    """The invariance table's calibrated rows: ``(quantity, value, sigmas, yaw_ratio, input_dim, scale_ratio)`` of
    sigma_cx at its bound alone, and of every parameter of :data:`stereo_uq.trust.curves.CALIBRATION_BOUNDS` at its
    bound at once with a yaw ratio of 0.5 and the focal length at the largest tabulated scale ratio (the baseline in
    its place is tabulated, :func:`_other_kinds`), at the smallest tabulated input dimension that holds them; each
    against the calibrated curves of the same yaw ratio, scale ratio and input dimension."""
    f, sd = CURVE_RIG["focal_px"], sigma_disparity_px(CURVE_RIG["sigma_px"])
    B = CALIBRATION_BOUNDS
    dims = dims_of(curves)
    top = float(curves.loc[dims > 4, "scale_ratio"].max()) if "scale_ratio" in curves and (dims > 4).any() else 0.0
    every = {"sigma_cx_px": B["sigma_cx/sigma_d"] * sd, "sigma_cy_px": B["sigma_cy/sigma_d"] * sd,
             "sigma_pitch_deg": B["sigma_pitch_deg"]}
    rows = [("sigma_cx/sigma_d", B["sigma_cx/sigma_d"], {"sigma_cx_px": every["sigma_cx_px"]}, 0.0, 5, 0.0)]
    if top > 0:
        every = {**every, "sigma_focal_px": top * f}
    # the smallest tabulated input dimension that holds them all and the yaw (the others made up by inert parameters)
    held = np.unique(dims[dims >= 4 + len(every) + 1])
    if held.size:
        rows.append(("calibration bounds, f sigma_yaw/sigma_d", 0.5, every, 0.5, int(held[0]), top))
    return tuple(rows)
