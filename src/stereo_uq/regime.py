"""The regime map: where does each propagator stop being trustworthy, as a function of d / sigma_d?

``d / sigma_d`` (disparity over its standard deviation) governs the
non-linearity of stereo triangulation: every sweep (depth, baseline, focal
length, pixel noise) moves a point along this one axis. A method is
*trusted* at a point while its ellipsoid covers at least ``coverage_min`` of the
MC samples and its ``KL(MC || method)`` stays below ``kl_max``.

The threshold of a criterion is where the metric, interpolated linearly in
``log(d / sigma_d)`` between the points of a sweep sorted by ``d / sigma_d``,
first crosses its limit coming from the near-linear end. Its MC uncertainty
interval is given by the crossings of the metric +- one standard error.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

__all__ = ["crossing", "trust_thresholds", "CRITERIA"]

#: criterion -> (metric column, s.e. column, "above" if the limit is an upper bound)
CRITERIA = {
    "coverage": ("coverage", "coverage_se", "below"),
    "kl": ("kl_mc_method_nats", "kl_mc_method_nats_se", "above"),
}


def crossing(x, y, limit: float, bad: str) -> float:
    """First ``x`` (scanning from the largest) at which ``y`` violates ``limit``, interpolated.

    ``bad`` is "below" (violation: ``y < limit``) or "above" (``y > limit``).
    Interpolation is linear in ``log x`` (and in ``log y`` for "above", where y is a divergence).
    Returns ``x.min()`` if no violation occurs (trusted over the whole range) and
    ``x.max()`` if the first point already violates.
    """
    order = np.argsort(x)[::-1]
    x, y = np.asarray(x, dtype=float)[order], np.asarray(y, dtype=float)[order]
    viol = y < limit if bad == "below" else y > limit
    if not viol.any():
        return float(x[-1])
    k = int(np.argmax(viol))
    if k == 0:
        return float(x[0])
    lx = np.log(x[k - 1 : k + 1])
    if bad == "above":
        ly, ll = np.log(np.maximum(y[k - 1 : k + 1], 1e-300)), np.log(limit)
    else:
        ly, ll = y[k - 1 : k + 1], limit
    t = (ll - ly[0]) / (ly[1] - ly[0]) if ly[1] != ly[0] else 0.0
    return float(np.exp(lx[0] + np.clip(t, 0, 1) * (lx[1] - lx[0])))


def trust_thresholds(metrics: pd.DataFrame, coverage_min: float, kl_max: float) -> pd.DataFrame:
    """Threshold d / sigma_d per method and criterion, with its MC interval.

    ``metrics`` is one sweep (rows: point x method) with ``d_over_sigma_d`` and
    the metric columns of :data:`CRITERIA`. Returns one row per method and
    criterion with ``threshold``, ``threshold_low``, ``threshold_high``,
    ``limit`` and ``status``: "crossed" (the metric fails its limit), "limited by
    unstable MC moments" (KL: the next point's MC moments are not converged,
    so the threshold is an upper bound on the trustworthy d/sigma_d that MC can
    certify), "crossed (method undefined beyond)", "trusted over the whole range"
    or "not trusted anywhere in the range".
    """
    rows = []
    limits = {"coverage": coverage_min, "kl": kl_max}
    for (method, variant), g in metrics.groupby(["method", "variant"], sort=False):
        x = g["d_over_sigma_d"].to_numpy()
        valid = g["method_valid"].to_numpy() if "method_valid" in g else np.ones(len(g), bool)
        unstable = g["moments_unstable"].to_numpy() if "moments_unstable" in g else np.zeros(len(g), bool)
        for crit, (col, se, bad) in CRITERIA.items():
            y, s, lim = g[col].to_numpy(), g[se].to_numpy(), limits[crit]
            # KL compares moments: where the MC moments are unstable it is not defined, and no
            # Gaussian describes the point faithfully, so that point counts as a violation
            ok = valid & ~unstable if crit == "kl" else valid
            # where the method is undefined it is not trusted: give it a value that fails the limit
            y = np.where(ok, y, 0.0 if bad == "below" else np.inf)
            s = np.where(ok, s, 0.0)
            t = crossing(x, y, lim, bad)
            # the "optimistic" curve is the metric moved towards trust by one s.e.
            opt = y + s if bad == "below" else np.maximum(y - s, 0)
            pes = y - s if bad == "below" else y + s
            a, b = crossing(x, opt, lim, bad), crossing(x, pes, lim, bad)
            viol = (y < lim) if bad == "below" else (y > lim)
            if not viol.any():
                status = "trusted over the whole range"
            elif viol[np.argmax(x)]:
                status = "not trusted anywhere in the range"
            else:  # why the first violation (from the near-linear end) happens
                first = np.argsort(x)[::-1][np.argmax(viol[np.argsort(x)[::-1]])]
                status = ("crossed (method undefined beyond)" if not valid[first]
                          else "limited by unstable MC moments" if crit == "kl" and unstable[first] else "crossed")
            rows.append({"method": method, "variant": variant, "criterion": crit, "limit": lim,
                         "threshold": t, "threshold_low": min(a, b), "threshold_high": max(a, b),
                         "status": status, "range_min": float(x.min()), "range_max": float(x.max())})
    return pd.DataFrame(rows)
