"""Regime-aware covariances for a user's own points: the chapter's verdict applied point by point.

:func:`triangulate_with_uncertainty` triangulates matched pixels of a rectified rig and gives each point
the Gaussian of the cheapest Cartesian propagator that the chapter's criteria (:mod:`stereo_uq.regime`:
coverage of the ellipsoid and the Hellinger distance to the exact distribution) trust at the point's
``d / sigma_d``, in the order of :data:`COST_ORDER`. Where none is trusted the point is flagged
(``trusted = False``) and still gets a covariance, from the Cartesian method trusted furthest; its
inverse-depth Gaussian, exact for a rectified rig, is returned for every point and is the one to use there.

The thresholds come from a regime table, either the pipeline's own ``results/regime/thresholds.parquet``
(``thresholds=PATH`` or a DataFrame), or, by default, from a quick sweep on the rig and noise given
(:func:`stereo_uq.sweeps.sweep`: about 5-10 s, once per rig and noise in a process). A method counts as
trusted at ``d / sigma_d >= threshold_high``, the cautious end of its threshold's interval; where a
method was trusted over the whole swept range, down to the smallest ``d / sigma_d`` swept.
"""

from __future__ import annotations

import functools
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from .regime import NOWHERE, WHOLE_RANGE
from .stereo import RectifiedStereo

__all__ = ["TriangulationResult", "triangulate_with_uncertainty", "trusted_from", "COST_ORDER"]

#: Cartesian propagators from the cheapest (benchmarks/README.md, the runtime table) to the dearest.
COST_ORDER = ("linearised", "unscented", "cubature", "second_order", "gauss_hermite")


@dataclass
class TriangulationResult:
    """Per point: ``points`` (N, 3) and ``cov`` (N, 3, 3) in the rig frame (metres), the ``method`` (N,) used,
    whether the chapter's criteria ``trusted`` (N,) it, ``d_over_sigma_d`` (N,), and the inverse-depth
    Gaussian ``inverse_depth_mean`` (N, 3) and ``inverse_depth_cov`` (N, 3, 3) of ``(X/Z, Y/Z, 1/Z)``;
    ``thresholds_source`` says where the thresholds came from."""

    points: np.ndarray
    cov: np.ndarray
    method: np.ndarray
    trusted: np.ndarray
    d_over_sigma_d: np.ndarray
    inverse_depth_mean: np.ndarray
    inverse_depth_cov: np.ndarray
    thresholds_source: str


def trusted_from(thresholds: pd.DataFrame, method: str, d_over_sigma_d) -> np.ndarray:
    """Where ``method`` is trusted, by the ``verdict`` row of a regime table (see the module docstring)."""
    v = thresholds[(thresholds["method"] == method) & (thresholds["criterion"] == "verdict")]
    if v.empty:
        raise ValueError(f"the regime table has no verdict for method {method!r}")
    r = v.iloc[0]
    x = np.asarray(d_over_sigma_d, dtype=float)
    if r["status"] == WHOLE_RANGE:
        return x >= r["range_min"]
    if r["status"] == NOWHERE:
        return np.zeros(x.shape, bool)
    return x >= r["threshold_high"]


@functools.lru_cache(maxsize=16)
def _quick_thresholds(focal_px: float, baseline_m: float, sigma_px: float, corr_u: float):
    import logging

    from .sweeps import sweep
    from .regime import DEFAULT_LIMITS, trust_thresholds

    t0 = time.perf_counter()
    logger = logging.getLogger("stereo_uq")
    level = logger.level
    logger.setLevel(logging.ERROR)  # methods undefined at far sweep points are expected, and flagged in the table
    try:
        m = sweep(focal_px, baseline_m, sigma_px, np.geomspace(60.0, 3.0, 24), corr_u, list(COST_ORDER))
    finally:
        logger.setLevel(level)
    thr = trust_thresholds(m, DEFAULT_LIMITS)
    return thr, f"a quick sweep on this rig and noise ({time.perf_counter() - t0:.1f} s)"


def _pixel_cov(pixel_cov, N: int) -> np.ndarray:
    from .noise import pixel_covariance

    c = np.asarray(pixel_cov, dtype=float)
    if c.ndim == 0:
        return pixel_covariance(np.full(N, float(c)))
    if c.shape == (4, 4):
        return np.broadcast_to(c, (N, 4, 4)).copy()
    if c.shape == (N, 4, 4):
        return c
    raise ValueError(f"pixel_cov must be a sigma in px, a (4, 4) or an ({N}, 4, 4) array, got shape {c.shape}")


def triangulate_with_uncertainty(pixels, rig: RectifiedStereo, pixel_cov, method: str = "auto",
                                 thresholds=None) -> TriangulationResult:
    """Triangulate ``pixels`` (N, 4) of a rectified ``rig`` with the Gaussian the chapter's verdict allows.

    Parameters
    ----------
    pixels : array_like, shape (N, 4)
        ``(uL, vL, uR, vR)`` in pixels.
    rig : RectifiedStereo
    pixel_cov : float, (4, 4) or (N, 4, 4)
        Pixel noise: a standard deviation in pixels (isotropic, independent), or covariances (px^2).
    method : str
        ``"auto"`` (the cheapest trusted Cartesian propagator per point) or one name of
        :data:`COST_ORDER` to force it (``trusted`` then says whether that method is trusted).
    thresholds : str, path, pandas.DataFrame or None
        A regime table (``results/regime/thresholds.parquet`` or its DataFrame); None: a quick sweep.

    Returns
    -------
    TriangulationResult
    """
    from .io import read_table
    from .models import build_model
    from .methods import method_call, propagate_points
    from .propagate import linearised

    px = np.asarray(pixels, dtype=float)
    if px.ndim != 2 or px.shape[1] != 4:
        raise ValueError(f"pixels must have shape (N, 4), got {px.shape}")
    N = len(px)
    cov = _pixel_cov(pixel_cov, N)
    dsd = rig.disparity(px) / rig.sigma_disparity(cov)
    if method != "auto" and method not in COST_ORDER:
        raise ValueError(f"method must be 'auto' or one of {COST_ORDER}, got {method!r}")
    if thresholds is None:
        sig = float(np.median(np.sqrt(0.5 * (cov[:, 0, 0] + cov[:, 2, 2]))))
        corr = float(np.median(cov[:, 0, 2] / np.sqrt(cov[:, 0, 0] * cov[:, 2, 2])))
        thr, source = _quick_thresholds(rig.focal_px, rig.baseline_m, round(sig, 6), round(corr, 6))
    elif isinstance(thresholds, pd.DataFrame):
        thr, source = thresholds, "the regime table given"
    else:
        thr, source = read_table(thresholds, "regime")[0], f"the pipeline's regime table {thresholds}"
    trust = {m: trusted_from(thr, m, dsd) for m in COST_ORDER}
    if method == "auto":
        choice = np.full(N, "", dtype=object)
        for m in reversed(COST_ORDER):  # the cheapest trusted method wins
            choice[trust[m]] = m
        trusted = choice != ""
        verdict = thr[thr["criterion"] == "verdict"].set_index("method")["threshold"]
        robust = min(COST_ORDER, key=lambda m: verdict[m])
        choice[~trusted] = robust
    else:
        choice, trusted = np.full(N, method, dtype=object), trust[method]
    model = build_model("rectified", rig.focal_px, rig.baseline_m, rig.cx, rig.cy)
    points, C = np.full((N, 3), np.nan), np.full((N, 3, 3), np.nan)
    ids = np.arange(N)
    for m in COST_ORDER:
        rows = np.flatnonzero(choice == m)
        if rows.size:
            fn, func, kw, _ = method_call(model, m)
            points[rows], C[rows], _, failure = propagate_points(fn, func, px[rows], cov[rows], kw, ids[rows], m, 0)
            bad = rows[failure != ""]
            if bad.size and m != "linearised":  # undefined there (a sigma point with d <= 0): linearisation
                fn, func, kw, _ = method_call(model, "linearised")
                points[bad], C[bad], _, _ = propagate_points(fn, func, px[bad], cov[bad], kw, ids[bad], "linearised", 0)
                choice[bad], trusted[bad] = "linearised", trust["linearised"][bad]
    undefined = ~np.isfinite(points).all(axis=1)
    choice[undefined], trusted[undefined] = "undefined (disparity <= 0)", False
    id_mean, id_cov = linearised(rig.inverse_depth, px, cov, jacobian=rig.inverse_depth_jacobian)
    return TriangulationResult(points, C, choice, trusted, dsd, id_mean, id_cov, source)
