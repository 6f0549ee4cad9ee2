"""Regime-aware covariances for a user's own points: the chapter's verdict applied point by point.

:func:`triangulate_with_uncertainty` triangulates matched pixels of a rectified rig and gives each point
the Gaussian of the cheapest Cartesian propagator that the chapter's criteria
(:mod:`stereo_uq.evaluation.thresholds`: coverage of the ellipsoid and the Hellinger distance to the exact
distribution) trust at the point's ``d / sigma_d``, in the order of :data:`COST_ORDER`. Where none is trusted
the point is flagged (``trusted = False``) and still gets a covariance, from the Cartesian method trusted
furthest; its inverse-depth Gaussian, exact for a rectified rig under Gaussian pixel noise, is returned for
every point and is the one to use there.

The thresholds come from a regime table, either the pipeline's own ``results/regime/thresholds.parquet``
(``thresholds=PATH`` or a DataFrame), or, by default, from the curves shipped with the library
(:mod:`stereo_uq.trust.curves`: a lookup, interpolated in the uL-uR correlation and, with calibration
uncertainty, in the yaw ratio f sigma_yaw / sigma_d), and where those do not apply (a correlation outside the
table, calibration sigmas beyond the calibrated curves' bounds) from a quick sweep on the rig and noise given
(:func:`stereo_uq.trust.sweeps.sweep`: about 5-10 s, once per rig and noise in a process). A method counts as
trusted at ``d / sigma_d >= threshold_high``, the cautious end of its threshold's interval; where a
method was trusted over the whole swept range, down to the smallest ``d / sigma_d`` swept.
"""

from __future__ import annotations

import functools
import logging
import time
from dataclasses import dataclass

import numpy as np
import pandas as pd

from stereo_uq.core.cholesky import cholesky
from stereo_uq.evaluation.thresholds import DEFAULT_LIMITS, NOWHERE, UNDEFINED, WHOLE_RANGE, trust_thresholds
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.geometry.models import build_model
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.pipeline.store import read_table
from stereo_uq.propagation.calibrated import CalibrationSigmas, calibrated
from stereo_uq.propagation.methods import method_call, propagate_points
from stereo_uq.propagation.propagators import linearised
from stereo_uq.propagation.registry import COST_ORDER
from stereo_uq.trust.advice import shipped_regime
from stereo_uq.trust.sweeps import sweep

log = logging.getLogger("stereo_uq")

__all__ = ["TriangulationResult", "triangulate_with_uncertainty", "trusted_from", "COST_ORDER", "PIXEL_COLUMNS"]

#: Cartesian propagators from the cheapest (benchmarks/README.md, the runtime table) to the dearest.


@dataclass
class TriangulationResult:
    """Per point, in the rig frame (metres):

    - ``points`` (N, 3): the triangulated point (the rig's triangulation of the measured pixels);
    - ``method_mean`` (N, 3) and ``cov`` (N, 3, 3): the Gaussian of the ``method`` (N,) used (the mean of a
      propagator is not the triangulated point: the UT's and second order's include the depth bias);
    - ``trusted`` (N,): whether the chapter's criteria trust that method at the point's ``d_over_sigma_d``;
    - ``inverse_depth_mean`` (N, 3), ``inverse_depth_cov`` (N, 3, 3): the Gaussian of ``(X/Z, Y/Z, 1/Z)``,
      exact for a rectified rig under Gaussian pixel noise, for every point;
    - ``valid`` (N,): False where the pixels are not finite or the disparity is <= 0 (``method`` says
      which; every other field is NaN there).

    ``thresholds_source`` says where the thresholds came from, ``calibration`` which calibration uncertainty
    the covariances include (``"none"``: pixel noise alone). With ``method="inverse_depth"``,
    ``method_mean`` and ``cov`` are the inverse-depth Gaussian's."""

    points: np.ndarray
    method_mean: np.ndarray
    cov: np.ndarray
    method: np.ndarray
    trusted: np.ndarray
    d_over_sigma_d: np.ndarray
    inverse_depth_mean: np.ndarray
    inverse_depth_cov: np.ndarray
    valid: np.ndarray
    thresholds_source: str
    calibration: str = "none"


def trusted_from(thresholds: pd.DataFrame, method: str, d_over_sigma_d) -> np.ndarray:
    """Where ``method`` is trusted, by the ``verdict`` row of a regime table (see the module docstring)."""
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


@functools.lru_cache(maxsize=16)
def _quick_thresholds(focal_px: float, baseline_m: float, sigma_px: float, corr_u: float, calibration=()):
    """A quick sweep's regime table; ``calibration``: the items of a calibration-sigma mapping (the sweep then
    draws a rig for every sample, and the Hellinger criterion judges by the ensemble's mixture density,
    :mod:`stereo_uq.groundtruth.ensemble`)."""
    cal = CalibrationSigmas.from_mapping(dict(calibration))

    t0 = time.perf_counter()
    logger = logging.getLogger("stereo_uq")
    level = logger.level
    logger.setLevel(logging.ERROR)  # methods undefined at far sweep points are expected, and flagged in the table
    try:
        m = sweep(focal_px, baseline_m, sigma_px, np.geomspace(60.0, 3.0, 24), corr_u, list(COST_ORDER),
                  calibration=cal)
    finally:
        logger.setLevel(level)
    thr = trust_thresholds(m, DEFAULT_LIMITS)
    return thr, f"a quick sweep on this rig and noise ({time.perf_counter() - t0:.1f} s)"


PIXEL_COLUMNS = ("uL", "vL", "uR", "vR")


def _pixels(pixels) -> np.ndarray:
    """``(N, 4)`` float pixels from an array or a DataFrame with columns uL, vL, uR, vR (by name)."""
    if isinstance(pixels, pd.DataFrame):
        missing = [c for c in PIXEL_COLUMNS if c not in pixels.columns]
        if missing:
            raise ValueError(f"pixels: a DataFrame needs columns {list(PIXEL_COLUMNS)} (read by name), missing "
                             f"{missing}; it has {list(pixels.columns)}")
        pixels = pixels[list(PIXEL_COLUMNS)].to_numpy()
    raw = np.asarray(pixels)
    if np.iscomplexobj(raw):
        raise ValueError("pixels must be real numbers: got a complex array (its imaginary part would be dropped)")
    try:
        px = np.asarray(raw, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("pixels must be numbers, an (N, 4) array of (uL, vL, uR, vR)") from None
    if px.ndim == 1 and px.size == 4:
        px = px[None, :]
    if px.ndim != 2 or px.shape[1] != 4:
        raise ValueError(f"pixels must have shape (N, 4) (uL, vL, uR, vR), got {px.shape}")
    return px


def _pixel_cov(pixel_cov, N: int) -> np.ndarray:
    """Covariances from a sigma (px), per-point sigmas (N,), a (4, 4) or an (N, 4, 4) array, checked, with errors
    naming ``pixel_cov``: ``(4, 4)`` when every point shares one (a sigma or a (4, 4)), else ``(N, 4, 4)``."""
    if np.iscomplexobj(pixel_cov):
        raise ValueError("pixel_cov must be real numbers: got a complex array")
    try:
        c = np.asarray(pixel_cov, dtype=float)
    except (TypeError, ValueError):
        raise ValueError("pixel_cov must be a sigma in px, (N,) sigmas, a (4, 4) or an (N, 4, 4) array of numbers") \
            from None
    if c.ndim == 0:
        if not (np.isfinite(c) and c > 0):
            raise ValueError(f"pixel_cov: a pixel sigma must be a finite number > 0 px, got {float(c)!r}")
        return np.eye(4) * float(c) ** 2  # shared by every point
    if c.shape == (N,) and N != 4:  # one isotropic sigma per point (for N = 4 a (4,) is ambiguous: refused below)
        bad = np.flatnonzero(~(np.isfinite(c) & (c > 0)))
        if bad.size:
            raise ValueError(f"pixel_cov: per-point sigmas must be finite numbers > 0 px, got {float(c[bad[0]])!r} at point "
                             f"{int(bad[0])}")
        return pixel_covariance(c)
    if c.shape != (4, 4) and c.shape != (N, 4, 4):
        raise ValueError(f"pixel_cov must be a sigma in px, ({N},) sigmas, a (4, 4) or an ({N}, 4, 4) array, got "
                         f"shape {c.shape}")
    try:  # one factorisation checks finiteness, symmetry and positive definiteness
        cholesky(c, "pixel_cov", rtol=1e-9)
    except ValueError as exc:
        text = str(exc)
        if "non-finite" in text:
            raise ValueError("pixel_cov: covariances must be finite") from None
        if "not symmetric" in text:
            raise ValueError("pixel_cov: covariances must be symmetric") from None
        i = int(text.split("[", 1)[1].split("]", 1)[0])
        ev = np.linalg.eigvalsh(c if c.ndim == 2 else c[i])[0]
        raise ValueError(f"pixel_cov is not positive definite at point {i} (smallest eigenvalue {ev:.3g} px^2): "
                         "a variance is <= 0 or the coordinates are perfectly correlated") from None
    return c


def _rig(rig) -> RectifiedStereo:
    if isinstance(rig, RectifiedStereo):
        return rig
    if hasattr(rig, "stereo") and isinstance(rig.stereo, RectifiedStereo):  # a read_calibration() result
        return rig.stereo
    raise ValueError(f"rig must be a RectifiedStereo (for a calibration file: read_calibration(path).stereo), got "
                     f"{type(rig).__name__}")


def triangulate_with_uncertainty(pixels, rig: RectifiedStereo, pixel_cov, method: str = "auto",
                                 thresholds=None, calibration_sigma=None, edge_distance_px=None,
                                 disparity_map=None, screen_min_edge_px: float | None = None,
                                 edge_jump_px: float = 1.0) -> TriangulationResult:
    """Triangulate ``pixels`` (N, 4) of a rectified ``rig`` with the Gaussian the chapter's verdict allows.

    Parameters
    ----------
    pixels : array_like (N, 4) or pandas.DataFrame
        ``(uL, vL, uR, vR)`` in pixels; a DataFrame is read by its column names ``uL, vL, uR, vR``.
    rig : RectifiedStereo
        Or the result of :func:`stereo_uq.read_calibration` (its ``.stereo`` is used).
    pixel_cov : float, (N,), (4, 4) or (N, 4, 4)
        Pixel noise: a standard deviation in pixels (isotropic, independent), one per point, or covariances (px^2).
    method : str
        ``"auto"`` (the cheapest trusted Cartesian propagator per point), one name of :data:`COST_ORDER`
        to force it (``trusted`` then says whether that method is trusted), or ``"inverse_depth"``.
    thresholds : str, path, pandas.DataFrame or None
        A regime table (``results/regime/thresholds.parquet`` or its DataFrame); None: the shipped curves
        where they apply, else a quick sweep.
    calibration_sigma : mapping, optional
        One-sigma uncertainties of the rig's parameters, with the keys of the config's ``noise.calibration``
        (``sigma_focal_px``, ``sigma_baseline_m``, ``sigma_cx_px``, ``sigma_cy_px``, ``sigma_yaw_deg``,
        ``sigma_pitch_deg``; missing keys are 0). Every covariance (the methods' and the inverse-depth one)
        then includes them: each method propagates the augmented input (pixels, parameters). The thresholds
        are looked up in the shipped calibrated curves (keyed by f sigma_yaw / sigma_d and the input
        dimension), the other parameters within :data:`stereo_uq.trust.curves.CALIBRATION_BOUNDS`; beyond
        them a quick sweep draws a rig for every sample (the Hellinger distance to the ensemble's mixture
        density, :mod:`stereo_uq.groundtruth.ensemble`). ``calibration`` and ``thresholds_source`` say so.
    edge_distance_px : (N,), optional
        Each point's distance (px) to the nearest depth edge of the matcher's own map; or give
        ``disparity_map`` (H, W) and it is computed (:func:`stereo_uq.realdata.screening.matcher_edge_distance`
        with ``edge_jump_px``) at each point's left pixel. With ``screen_min_edge_px`` (``noise`` prints the
        screening distance of your matcher), a point nearer an edge is screened: ``trusted = False``,
        ``method`` says why, and it gets no Gaussian (NaN ``cov``, ``method_mean`` and inverse-depth fields),
        since real errors there are outliers no covariance describes.

    Returns
    -------
    TriangulationResult
        A point with non-finite pixels or a disparity <= 0 is marked (``valid = False``) instead of
        failing the batch; N = 0 gives an empty result. Where a forced or chosen method is undefined
        (a sigma point with d <= 0), linearisation is used there; one log line summarises such points.
    """
    near = _near_edge(pixels, edge_distance_px, disparity_map, screen_min_edge_px, edge_jump_px)
    r = _triangulate(pixels, rig, pixel_cov, method, thresholds, calibration_sigma)
    if near is None or not near[0].any():
        return r
    bad, dist = near
    r.method[bad] = [f"screened (near a depth edge: {x:.3g} px < {screen_min_edge_px:g} px)" for x in dist[bad]]
    r.trusted[bad] = False
    for a in (r.method_mean, r.cov, r.inverse_depth_mean, r.inverse_depth_cov):
        a[bad] = np.nan
    log.info("triangulate_with_uncertainty: %d of %d points within %g px of a depth edge screened (no Gaussian)",
             int(bad.sum()), bad.size, screen_min_edge_px)
    return r


def _near_edge(pixels, edge_distance_px, disparity_map, screen_min_edge_px, edge_jump_px):
    """``(near, distance)`` per point, or None without a screening distance; each input checked, naming it."""
    if screen_min_edge_px is None:
        if edge_distance_px is not None or disparity_map is not None:
            raise ValueError("edge_distance_px / disparity_map need screen_min_edge_px (the screening distance "
                             "stereo-uq noise prints for your matcher)")
        return None
    if not (np.isfinite(screen_min_edge_px) and screen_min_edge_px >= 0):
        raise ValueError(f"screen_min_edge_px must be a finite number >= 0, got {screen_min_edge_px!r}")
    if (edge_distance_px is None) == (disparity_map is None):
        raise ValueError("screen_min_edge_px needs edge_distance_px (N,) or disparity_map (H, W), one of them")
    px = _pixels(pixels)
    if disparity_map is not None:
        from stereo_uq.realdata.screening import matcher_edge_distance

        dmap = np.asarray(disparity_map, dtype=float)
        if dmap.ndim != 2:
            raise ValueError(f"disparity_map must be a 2-D map (H, W), got shape {dmap.shape}")
        e = matcher_edge_distance(dmap, edge_jump_px)
        with np.errstate(invalid="ignore"):
            x = np.clip(np.rint(np.nan_to_num(px[:, 0], nan=0.0)), 0, dmap.shape[1] - 1).astype(int)
            y = np.clip(np.rint(np.nan_to_num(px[:, 1], nan=0.0)), 0, dmap.shape[0] - 1).astype(int)
        dist = e[y, x]
    else:
        dist = np.asarray(edge_distance_px, dtype=float).reshape(-1)
        if dist.shape != (len(px),) or np.isnan(dist).any():
            raise ValueError(f"edge_distance_px must be {len(px)} numbers (one per point, no NaN), got shape "
                             f"{np.shape(edge_distance_px)}")
    return dist < screen_min_edge_px, dist


def _triangulate(pixels, rig, pixel_cov, method, thresholds, calibration_sigma) -> TriangulationResult:
    """:func:`triangulate_with_uncertainty` without the edge screening."""
    rig = _rig(rig)
    px = _pixels(pixels)
    N = len(px)
    cov = _pixel_cov(pixel_cov, N)  # (4, 4) when every point shares it: no per-point copies
    shared = cov.ndim == 2
    try:
        cal = CalibrationSigmas.from_mapping(calibration_sigma)
    except ValueError as exc:
        raise ValueError(f"calibration_sigma: {str(exc).removeprefix('calibration sigmas: ')}") from None
    cal_text = cal.describe() if cal.any else "none"
    if method != "auto" and method not in COST_ORDER + ("inverse_depth",):
        raise ValueError(f"method must be 'auto', 'inverse_depth' or one of {COST_ORDER}, got {method!r}")
    finite = np.isfinite(px).all(axis=1)
    with np.errstate(invalid="ignore"):
        ok = finite & (px[:, 0] - px[:, 2] > 0)
    every = bool(ok.all())  # the common case: no copies of the inputs or the outputs
    pv = px_ok = px if every else px[ok]  # pv becomes the augmented input with calibration; px_ok stays pixels
    cv = cov if shared or every else cov[ok]
    dsd_ok = rig.disparity(pv) / rig.sigma_disparity(cv)
    dsd = dsd_ok if every else np.full(N, np.nan)
    if not every:
        dsd[ok] = dsd_ok
    if not ok.any():
        swapped = finite.any() and bool((px[finite, 0] < px[finite, 2]).all())
        if swapped:
            log.warning("triangulate_with_uncertainty: every point has uL < uR (disparity < 0): are the left and right "
                        "pixels swapped? The columns are (uL, vL, uR, vR)")
        nan3, nan33 = np.full((N, 3), np.nan), np.full((N, 3, 3), np.nan)
        neg = "undefined (disparity <= 0; left and right swapped?)" if swapped else "undefined (disparity <= 0)"
        reason = np.where(finite, neg, "undefined (non-finite pixels)").astype(object)
        return TriangulationResult(nan3, nan3.copy(), nan33, reason, np.zeros(N, bool), dsd, nan3.copy(), nan33.copy(),
                                   ok, "none (no valid point)", cal_text)
    thr, source = _thresholds_for(thresholds, rig, cv, cal)
    idx = np.arange(N) if every else np.flatnonzero(ok)
    code, trusted, trust = _choose(method, thr, dsd_ok, idx.size)
    model = build_model("rectified", rig.focal_px, rig.baseline_m, rig.cx, rig.cy)
    if cal.any:  # every method on the augmented input (pixels, rig parameters)
        model, pv, cv = calibrated(model, pv, np.broadcast_to(cv, (idx.size, 4, 4)) if shared else cv, cal)
        shared = False
        log.info("triangulate_with_uncertainty: calibration uncertainty (%s) included in every covariance", cal_text)
    id_mean, id_cov = linearised(model.inverse_depth, pv, cv, jacobian=model.inverse_depth_jacobian)
    mean, C = _propagate_chosen(model, pv, cv, shared, code, trusted, trust, idx, N)
    inv = code == len(COST_ORDER)
    if inv.all():
        mean, C = id_mean, id_cov
    elif inv.any():
        mean[inv], C[inv] = id_mean[inv], id_cov[inv]
    choice = np.array(COST_ORDER + ("inverse_depth",), dtype=object)[code]
    if every:
        return TriangulationResult(rig.triangulate(px), mean, C, choice, trusted, dsd, id_mean, id_cov, ok, source,
                                   cal_text)
    out_method = np.where(finite, "undefined (disparity <= 0)", "undefined (non-finite pixels)").astype(object)
    out_method[idx] = choice
    full = lambda a, shape: (lambda o: (o.__setitem__(idx, a), o)[1])(np.full((N,) + shape, np.nan))  # noqa: E731
    trusted_all = np.zeros(N, bool)
    trusted_all[idx] = trusted
    return TriangulationResult(full(rig.triangulate(px_ok), (3,)), full(mean, (3,)), full(C, (3, 3)), out_method,
                               trusted_all, dsd, full(id_mean, (3,)), full(id_cov, (3, 3)), ok, source, cal_text)


def _thresholds_for(thresholds, rig: RectifiedStereo, cv: np.ndarray, cal) -> tuple[pd.DataFrame, str]:
    """The regime table a call uses and where it came from: given, read, looked up, or a quick sweep."""
    if isinstance(thresholds, pd.DataFrame):
        return thresholds, "the regime table given"
    if thresholds is not None:
        return read_table(thresholds, "regime")[0], f"the pipeline's regime table {thresholds}"
    sig = float(np.median(np.sqrt(0.5 * (cv[..., 0, 0] + cv[..., 2, 2]))))
    corr = float(np.median(cv[..., 0, 2] / np.sqrt(cv[..., 0, 0] * cv[..., 2, 2])))
    thr, source = shipped_regime(rig.focal_px, rig.baseline_m, float(np.median(rig.sigma_disparity(cv))),
                                 round(corr, 6), cal)
    if thr is not None:
        return thr, source
    thr, quick = _quick_thresholds(rig.focal_px, rig.baseline_m, round(sig, 6), round(corr, 6),
                                   tuple(sorted(cal.as_dict().items())))
    return thr, quick + f"; outside the shipped curves: {source}"


def _choose(method: str, thr: pd.DataFrame, dsd: np.ndarray, M: int):
    """Per valid point: the method's code (its index in :data:`COST_ORDER`, ``len(COST_ORDER)`` for inverse
    depth), whether it is trusted, and each Cartesian method's trusted mask."""
    trust = {m: trusted_from(thr, m, dsd) for m in COST_ORDER}
    if method == "auto":  # small integer codes: comparing a million strings costs more than the propagators
        code = np.full(M, -1, dtype=np.int8)
        for j in reversed(range(len(COST_ORDER))):  # the cheapest trusted method wins
            code[trust[COST_ORDER[j]]] = j
        trusted = code >= 0
        v = thr[thr["criterion"] == "verdict"].set_index("method")
        defined = [m for m in COST_ORDER if v.loc[m, "status"] != UNDEFINED] or list(COST_ORDER[:1])  # linearisation
        code[~trusted] = COST_ORDER.index(min(defined, key=lambda m: v.loc[m, "threshold"]))
    elif method == "inverse_depth":
        code, trusted = np.full(M, len(COST_ORDER), dtype=np.int8), np.ones(M, bool)
    else:
        code, trusted = np.full(M, COST_ORDER.index(method), dtype=np.int8), trust[method]
    return code, trusted, trust


def _propagate_chosen(model, pv, cv, shared: bool, code, trusted, trust: dict, idx, N: int):
    """Each Cartesian method on the points whose code it has; where it is undefined (a sigma point with
    d <= 0), linearisation (``code`` and ``trusted`` updated in place). ``(mean, cov)``, or ``(None, None)``
    where every point is inverse depth."""
    M = idx.size
    mean = C = None
    fell_back, reasons = 0, set()
    for j, m in enumerate(COST_ORDER):
        rows = np.flatnonzero(code == j)
        if not rows.size:
            continue
        whole = rows.size == M  # one method for every point: its arrays are the result
        p_r, c_r = (pv, cv) if whole else (pv[rows], cv if shared else cv[rows])
        fn, func, kw, _ = method_call(model, m)
        m_r, C_r, _, failure = propagate_points(fn, func, p_r, c_r, kw, idx[rows], m, 0, warn=False)
        if whole:
            mean, C = m_r, C_r
        else:
            if mean is None:
                mean, C = np.empty((M, 3)), np.empty((M, 3, 3))
            mean[rows], C[rows] = m_r, C_r
        bad = rows[failure != ""]
        if bad.size and m != "linearised":  # undefined there (a sigma point with d <= 0): linearisation
            fn, func, kw, _ = method_call(model, "linearised")
            mean[bad], C[bad], _, _ = propagate_points(fn, func, pv[bad], cv if shared else cv[bad], kw, idx[bad],
                                                       "linearised", 0, warn=False)
            code[bad], trusted[bad] = 0, trust["linearised"][bad]
            fell_back += bad.size
            reasons.update(f"{m}: {r}" for r in failure[failure != ""])
    if fell_back:  # the propagators' own reasons (a sigma point with d <= 0, too many quadrature nodes, ...)
        log.warning("triangulate_with_uncertainty: the chosen method is undefined at %d of %d points (%s); "
                    "linearisation used there", fell_back, N, "; ".join(sorted(reasons)[:3]))
    return mean, C
