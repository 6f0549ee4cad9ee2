"""The regime map: where does each propagator stop being trustworthy, as a function of d / sigma_d?

``d / sigma_d`` (disparity over its standard deviation) governs the
non-linearity of stereo triangulation: every sweep (depth, baseline, focal
length, pixel noise) moves a point along this one axis.

Criteria (:data:`CRITERIA`)
---------------------------
A method is *trusted* at a point while both **trust criteria** hold; both exist
at every point, whatever the tails of the depth distribution:

- ``coverage``: its ``level`` ellipsoid covers at least ``coverage_min`` of the
  Monte Carlo samples (a probability: no moment needed);
- ``hellinger``: the Hellinger distance between the exact distribution of the
  point (:mod:`stereo_uq.groundtruth.density`, on the declared estimand) and its Gaussian is
  at most ``hellinger_max`` (estimated with bounded variance).

``kl``, the moment KL divergence ``KL(MC || method)`` on the declared estimand,
is *reported* with its own threshold but does not decide trust: near the
boundary it depends on the estimand's ``d_min`` through the depth variance.

Thresholds
----------
The threshold of a criterion is where the metric, interpolated by a monotone
cubic in ``log(d / sigma_d)`` through the points of a sweep (:func:`crossing`),
first crosses its limit coming from the near-linear end. Its interval is given by the crossings of
the metric moved by ``+- z`` standard errors (``z = 2``, about 95 %): the two
thresholds of independent runs agree within their combined intervals.
The row ``verdict`` combines the trust criteria: the largest of their
thresholds (the first to fail), with the largest lower and upper ends.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.core.interp import brentq, pchip
from stereo_uq.geometry.estimand import depth_at_ratio, sigma_disparity_px

__all__ = ["crossing", "trust_thresholds", "regime_table", "CRITERIA", "TRUST_CRITERIA", "INTERVAL_Z", "STATUSES",
           "interpolation_range", "CROSSED", "CROSSED_UNDEFINED", "WHOLE_RANGE", "NOWHERE", "UNDEFINED",
           "CURVE_LEVELS", "level_column", "DEFAULT_LIMITS"]

#: criterion -> (metric column, s.e. column, "below"/"above": which side of the limit is a violation, role)
CRITERIA = {
    "coverage": ("coverage", "coverage_se", "below", "trust"),
    "hellinger": ("hellinger_exact", "hellinger_exact_se", "above", "trust"),
    "kl": ("kl_mc_method_nats", "kl_mc_method_nats_se", "above", "reported"),
}
TRUST_CRITERIA = tuple(k for k, v in CRITERIA.items() if v[3] == "trust")
#: The chapter's limits (config metrics.trust_coverage_min, trust_hellinger_max, trust_kl_max defaults).
DEFAULT_LIMITS = {"coverage": 0.9, "hellinger": 0.1, "kl": 0.05}
#: Half-width of the threshold interval in standard errors of the metric.
INTERVAL_Z = 2.0
#: The status of a threshold: the one home of these strings (compare with the names, never with literals).
CROSSED, CROSSED_UNDEFINED, WHOLE_RANGE, NOWHERE, UNDEFINED = STATUSES = (
    "crossed", "crossed (method undefined beyond)", "trusted over the whole range", "not trusted anywhere in the range",
    "method undefined over the whole range")


#: Ellipsoid levels whose coverage the shipped curves hold (:mod:`stereo_uq.trust.curves`).
CURVE_LEVELS = (0.5, 0.68, 0.8, 0.9, 0.95, 0.99)


def level_column(level: float, se: bool = False) -> str:
    """``coverage_950`` for level 0.95 (and ``coverage_950_se``): a column of the curves table."""
    return f"coverage_{int(round(1000 * level)):03d}" + ("_se" if se else "")


def crossing(x, y, limit: float, bad: str, stencil: tuple[int, int] = (2, 2), linear: bool = False) -> float:
    """First ``x`` (scanning from the largest) at which ``y`` violates ``limit``, interpolated.

    ``bad`` is "below" (violation: ``y < limit``) or "above" (``y > limit``).
    Interpolation is a monotone cubic (PCHIP, Fritsch & Carlson 1980) in ``log x`` (and in ``log y`` for
    "above", where y is a divergence) through up to two sweep points on each side of the crossing: a
    straight line between the two bracketing points is biased where the curve bends (the linearised
    coverage is concave in ``log(d / sigma_d)`` at its crossing: linear 5.13, exact 5.115, tested against
    quadrature). PCHIP passes through the points and keeps each interval monotone, so the crossing stays
    inside its bracket. Returns ``x.min()`` if no violation occurs (trusted over the whole range) and
    ``x.max()`` if the first point already violates. ``stencil = (a, b)``: the PCHIP goes through the ``a``
    points before the first violating one and the ``b`` from it on; ``linear``: the straight line between the
    bracketing points instead (:func:`interpolation_range` compares them).
    """
    return _crossing_at(_scan(x, y, limit, bad), stencil, linear)


def _scan(x, y, limit: float, bad: str):
    """What every interpolant of :func:`crossing` shares: the answer itself where no interpolation is needed (a
    float), else ``(x, k, lx, ly, ll)``, the points from the largest ``x``, the first violating one and the logs."""
    order = np.argsort(x)[::-1]
    x, y = np.asarray(x, dtype=float)[order], np.asarray(y, dtype=float)[order]
    viol = y < limit if bad == "below" else y > limit
    if not viol.any():
        return float(x[-1])
    k = int(np.argmax(viol))
    if k == 0:
        return float(x[0])
    if bad == "above":
        ly, ll = np.log(np.maximum(y, 1e-300)), np.log(limit)
    else:
        ly, ll = y, limit
    return x, k, np.log(x), ly, ll


def _crossing_at(scan, stencil: tuple[int, int] = (2, 2), linear: bool = False) -> float:
    """:func:`crossing` from its :func:`_scan`, for one stencil (or the straight line)."""
    if isinstance(scan, float):
        return scan
    x, k, lx, ly, ll = scan
    lo, hi = lx[k], lx[k - 1]  # violating, trusted
    idx = np.arange(max(0, k - stencil[0]), min(x.size, k + stencil[1]))
    idx = idx[np.isfinite(ly[idx]) & (np.abs(ly[idx]) < 600)]
    if not linear and idx.size >= 3 and np.all(np.diff(lx[idx][::-1]) > 0):
        p = pchip(lx[idx][::-1], ly[idx][::-1])  # scipy's PchipInterpolator and brentq, to the last bit
        g = lambda t: p(t) - ll  # noqa: E731
        if g(lo) * g(hi) < 0:
            return float(np.exp(brentq(g, lo, hi, xtol=1e-12)))
    t = (ll - ly[k - 1]) / (ly[k] - ly[k - 1]) if ly[k] != ly[k - 1] else 0.0
    return float(np.exp(hi + np.clip(t, 0, 1) * (lo - hi)))


def interpolation_range(x, y, limit: float, bad: str) -> tuple[float, float]:
    """The range of the crossing over interpolants through different neighbouring grid points: PCHIP on the
    default stencil and on one shifted each way, and the straight line between the bracketing points. Where
    the grid is coarse for the curve's bend the interpolants disagree, and the threshold's interval must
    include that disagreement, not only the Monte Carlo error (a dense grid makes it small)."""
    lo, hi, _ = _interpolations(x, y, limit, bad)
    return lo, hi


def _interpolations(x, y, limit: float, bad: str) -> tuple[float, float, float]:
    """:func:`interpolation_range` and the default stencil's crossing (its first interpolant), computed once."""
    scan = _scan(x, y, limit, bad)  # the interpolants differ only after it
    alts = [_crossing_at(scan, st) for st in ((2, 2), (3, 1), (1, 3))]
    alts.append(_crossing_at(scan, linear=True))
    return float(min(alts)), float(max(alts)), alts[0]


def _status(x, y, valid, lim, bad) -> str:
    if not np.any(valid):  # no Gaussian at any point (e.g. too many quadrature nodes): not "untrusted"
        return UNDEFINED
    viol = (y < lim) if bad == "below" else (y > lim)
    if not viol.any():
        return WHOLE_RANGE
    order = np.argsort(x)[::-1]
    if viol[order[0]]:
        return NOWHERE
    first = order[np.argmax(viol[order])]
    return CROSSED_UNDEFINED if not valid[first] else CROSSED


def trust_thresholds(metrics: pd.DataFrame, limits: dict, z: float = INTERVAL_Z, criteria=None) -> pd.DataFrame:
    """Threshold d / sigma_d (dimensionless) per method and criterion, with its interval, and the combined verdict.

    Parameters
    ----------
    metrics : pandas.DataFrame
        One sweep (rows: point x method) with ``method``, ``variant``,
        ``d_over_sigma_d``, ``method_valid`` and the columns of :data:`CRITERIA`.
    limits : dict
        ``criterion -> limit`` for every key of :data:`CRITERIA`.
    z : float
        Interval half-width in standard errors.
    criteria : sequence of str, optional
        The criteria to evaluate (default every key of :data:`CRITERIA`); the verdict binds on the trust
        criteria among them (at least one; with calibration uncertainty the Hellinger criterion compares with
        the ensemble's mixture density, :mod:`stereo_uq.groundtruth.ensemble`).

    Returns
    -------
    pandas.DataFrame
        One row per method x criterion (and ``verdict``) with ``role``, ``limit``,
        ``threshold``, ``threshold_low``, ``threshold_high``, ``status`` (one of
        :data:`STATUSES`), ``range_min``, ``range_max``.

    Raises
    ------
    ValueError
        If a metric is missing (NaN) at a point where the method is defined: an
        undefined criterion must never pass as trusted silently.
    """
    crits = {k: CRITERIA[k] for k in (criteria or CRITERIA)}
    missing = [k for k in crits if k not in limits]
    if missing:
        raise ValueError(f"limits lack criteria {missing}")
    rows = []
    for (method, variant), g in metrics.groupby(["method", "variant"], sort=False):
        x = g["d_over_sigma_d"].to_numpy()
        valid = g["method_valid"].to_numpy() if "method_valid" in g else np.ones(len(g), bool)
        crit_rows = {}
        for crit, (col, se, bad, role) in crits.items():
            y, s, lim = g[col].to_numpy(dtype=float), g[se].to_numpy(dtype=float), float(limits[crit])
            if np.any(valid & ~(np.isfinite(y) & np.isfinite(s))):
                i = int(np.argmax(valid & ~(np.isfinite(y) & np.isfinite(s))))
                raise ValueError(f"{method}/{variant}: {col} is not finite at d/sigma_d = {x[i]:.3g} "
                                 "where the method is defined")
            # where the method is undefined it is not trusted: give it a value that fails the limit
            y = np.where(valid, y, 0.0 if bad == "below" else np.inf)
            s = np.where(valid, s, 0.0)
            opt = y + z * s if bad == "below" else np.maximum(y - z * s, 0)  # moved towards trust
            pes = y - z * s if bad == "below" else y + z * s
            a, b = crossing(x, opt, lim, bad), crossing(x, pes, lim, bad)
            i_lo, i_hi, k = _interpolations(x, y, lim, bad)  # the grid's share of the uncertainty; k at (2, 2)
            crit_rows[crit] = {"method": method, "variant": variant, "criterion": crit, "role": role, "limit": lim,
                               "threshold": k, "threshold_low": min(a, b, i_lo),
                               "threshold_high": max(a, b, i_hi), "status": _status(x, y, valid, lim, bad),
                               "range_min": float(x.min()), "range_max": float(x.max())}
        rows += crit_rows.values()
        trust = [crit_rows[c] for c in TRUST_CRITERIA if c in crit_rows]
        if not trust:
            raise ValueError(f"the verdict needs at least one of the trust criteria {list(TRUST_CRITERIA)}")
        binding = max(trust, key=lambda r: r["threshold"])
        rows.append(dict(binding, criterion="verdict", role=f"binding: {binding['criterion']}", limit=np.nan,
                         threshold_low=max(r["threshold_low"] for r in trust),
                         threshold_high=max(r["threshold_high"] for r in trust)))
    return pd.DataFrame(rows)


def regime_table(metrics: pd.DataFrame, limits: dict, focal_px: float, baseline_m: float, sigma_px: float,
                 corr_u: float = 0.0) -> pd.DataFrame:
    """:func:`trust_thresholds` of the rectified rows of ``metrics``, with the depths (``depth_m``,
    ``depth_low_m``, ``depth_high_m``) the thresholds correspond to on the given rig and noise."""
    df = trust_thresholds(metrics[metrics["geometry"] == "rectified"], limits)
    sd = sigma_disparity_px(sigma_px, corr_u)
    for c in ("threshold", "threshold_low", "threshold_high"):
        df[c.replace("threshold", "depth") + "_m"] = depth_at_ratio(focal_px, baseline_m, df[c].to_numpy(), sd)
    return df
