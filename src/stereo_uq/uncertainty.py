"""Regime-aware covariances for a user's own points: the chapter's verdict applied point by point.

:func:`triangulate_with_uncertainty` triangulates matched pixels of a rectified rig and gives each point the
Gaussian of the cheapest Cartesian propagator that the chapter's criteria (coverage of the ellipsoid and the
Hellinger distance to the exact distribution) trust at the point's ``d / sigma_d``, in the order of
:data:`COST_ORDER`; where none is trusted the point is flagged and its inverse-depth Gaussian, exact for a
rectified rig under Gaussian pixel noise, is the one to use. The parts live in their layers: the inputs in
:mod:`stereo_uq.geometry.inputs`, where the thresholds come from in :mod:`stereo_uq.trust.regime_source`, the
propagation in :func:`stereo_uq.propagation.methods.propagate_by_code`, the edge screening in
:func:`stereo_uq.realdata.screening.screen_near_edges`.
"""

from __future__ import annotations

import logging
from dataclasses import dataclass, fields, replace

import numpy as np

from stereo_uq.geometry.estimand import sigma_px_of
from stereo_uq.geometry.inputs import PIXEL_COLUMNS, as_pixel_cov, as_pixels, as_rig, legacy_noise_arguments
from stereo_uq.geometry.models import build_model
from stereo_uq.propagation.calibrated import CalibrationSigmas, calibrated
from stereo_uq.propagation.methods import propagate_by_code
from stereo_uq.propagation.propagators import linearised
from stereo_uq.propagation.registry import COST_ORDER
from stereo_uq.realdata.screening import screen_near_edges
from stereo_uq.trust.regime_source import choose_methods, describe_sources, regime_groups, trusted_from

log = logging.getLogger("stereo_uq")

__all__ = ["TriangulationResult", "triangulate_with_uncertainty", "trusted_from", "COST_ORDER", "PIXEL_COLUMNS",
           "STATUSES"]

#: A point's ``status``: its method trusted there, not trusted (use the inverse-depth Gaussian), screened (near a
#: depth edge: no Gaussian), or invalid (non-finite pixels or a disparity <= 0: nothing).
STATUSES = ("trusted", "untrusted", "screened", "invalid")
_METHODS = np.array(COST_ORDER + ("inverse_depth",), dtype=object)
_TRUSTED = np.array(["untrusted", "trusted"], dtype=object)  # indexed by trusted: no string per point


@dataclass(frozen=True)
class TriangulationResult:
    """What :func:`triangulate_with_uncertainty` gives each point, in the rig frame; frozen, its arrays read-only.

    Parameters
    ----------
    points : ndarray (N, 3)
        The rig's triangulation of the measured pixels, m.
    method_mean : ndarray (N, 3)
        The mean of ``method``'s Gaussian, m (not the point: the UT's includes the depth bias).
    cov : ndarray (N, 3, 3)
        Its covariance, m^2.
    method : ndarray (N,) of str
        The propagator used: a name of :data:`COST_ORDER` or ``"inverse_depth"``; ``""`` where none.
    status : ndarray (N,) of str
        One of :data:`STATUSES`.
    reason : ndarray (N,) of str
        Why (``""`` where nothing is to say).
    trusted : ndarray (N,) of bool
        Whether the criteria trust ``method`` at the point's ``d_over_sigma_d``.
    d_over_sigma_d : ndarray (N,)
        Disparity over its standard deviation, dimensionless.
    inverse_depth_mean : ndarray (N, 3)
        The mean of ``(X/Z, Y/Z, 1/Z)`` (dimensionless, dimensionless, 1/m), for every valid point.
    inverse_depth_cov : ndarray (N, 3, 3)
        Its covariance (the squares of those units). With ``method="inverse_depth"`` ``method_mean`` and ``cov``
        are this Gaussian's.
    valid : ndarray (N,) of bool
        False where the pixels are not finite or the disparity is <= 0 px (every float field NaN there).
    thresholds_source : str
        Where the thresholds came from.
    calibration : str
        The calibration uncertainty the covariances include (``"none"``: pixel noise alone).
    uncertainty_model : str
        With ``uncertainty_model=``: which per-match model gave each point its pixel sigma (``"none"`` otherwise).
    gaussian_level : float or None
        The level at which each point's Gaussian is calibrated: its disparity sigma makes the Gaussian
        ``gaussian_level`` interval equal the per-match model's (real errors are heavier-tailed: at other levels
        use ``depth_interval_m``).
    pixel_sigma_px : ndarray (N,) or None
        Each point's isotropic pixel sigma from the per-match model, px (``sigma_d / sqrt 2``).
    depth_interval_levels : tuple of float
        The levels of ``depth_interval_m``.
    depth_interval_m : ndarray (N, L, 2) or None
        Each point's depth interval ``(Z_lo, Z_hi)`` in m at each level, from the per-match model's disparity
        interval (calibrated held out at every level; ``Z_hi`` inf where the interval reaches d <= 0).
    """

    points: np.ndarray
    method_mean: np.ndarray
    cov: np.ndarray
    method: np.ndarray
    status: np.ndarray
    reason: np.ndarray
    trusted: np.ndarray
    d_over_sigma_d: np.ndarray
    inverse_depth_mean: np.ndarray
    inverse_depth_cov: np.ndarray
    valid: np.ndarray
    thresholds_source: str
    calibration: str = "none"
    uncertainty_model: str = "none"
    gaussian_level: float | None = None
    pixel_sigma_px: np.ndarray | None = None
    depth_interval_levels: tuple = ()
    depth_interval_m: np.ndarray | None = None

    def __post_init__(self):
        for f in fields(self):
            if isinstance(getattr(self, f.name), np.ndarray):
                getattr(self, f.name).flags.writeable = False


def triangulate_with_uncertainty(pixels, rig, *args, pixel_sigma=None, pixel_cov=None, method: str = "auto",
                                 thresholds=None, calibration_sigma=None, edge_distance_px=None, disparity_map=None,
                                 screen_min_edge_px: float | None = None, edge_jump_px: float = 1.0,
                                 allow_sweep: bool = True, calibration_cov=None, uncertainty_model=None,
                                 left_image=None, gaussian_level: float = 0.68) -> TriangulationResult:
    """Triangulate ``pixels`` of a rectified ``rig`` with the Gaussian the chapter's verdict allows, per point.

    Parameters
    ----------
    pixels : array_like (N, 4) or pandas.DataFrame
        ``(uL, vL, uR, vR)`` in px; a DataFrame is read by its columns :data:`PIXEL_COLUMNS`.
    rig : RectifiedStereo
        Or a :func:`stereo_uq.read_calibration` result (its ``.stereo``).
    *args
        Deprecated: the old positional ``pixel_cov, method, thresholds, ...`` (a ``DeprecationWarning``).
    pixel_sigma : float or (N,), keyword-only
        Pixel noise as a standard deviation in px (isotropic, independent), shared or one per point.
    pixel_cov : (4, 4) or (N, 4, 4), keyword-only
        Pixel noise as covariances of ``(uL, vL, uR, vR)`` in px^2; give this or ``pixel_sigma``. A sigma passed
        as ``pixel_cov`` (a number or (N,)), or any argument after ``rig`` passed by position, still works, with
        a ``DeprecationWarning``.
    method : str
        ``"auto"`` (the cheapest trusted Cartesian propagator per point), a name of :data:`COST_ORDER` to force
        it (``trusted`` then says whether it is trusted), or ``"inverse_depth"``.
    thresholds : str, path, pandas.DataFrame or None
        A regime table (``results/regime/thresholds.parquet`` or its DataFrame) for every point; None: per point,
        the shipped curves where they apply, else a quick sweep (:mod:`stereo_uq.trust.regime_source`).
    calibration_sigma : mapping, optional
        One-sigma uncertainties of the rig's parameters, the keys of the config's ``noise.calibration``
        (``sigma_focal_px`` px, ``sigma_baseline_m`` m, ``sigma_cx_px``, ``sigma_cy_px`` px, ``sigma_yaw_deg``,
        ``sigma_pitch_deg`` deg; missing keys are 0): every covariance then includes them.
    edge_distance_px : (N,), optional
        Each point's distance in px to the nearest depth edge of the matcher's own map, or give
    disparity_map : (H, W), optional
        The matcher's own disparity map in px, and it is computed (:func:`stereo_uq.edge_distance`).
    screen_min_edge_px : float, optional
        The screening distance in px (``stereo-uq noise`` prints your matcher's): a point nearer an edge is
        ``"screened"`` and gets no Gaussian, since real errors there are outliers no covariance describes.
    edge_jump_px : float
        The disparity jump in px that makes an edge of ``disparity_map``.
    allow_sweep : bool
        Where the shipped curves do not apply: True runs a quick Monte Carlo sweep (5-10 s, once per rig and noise
        in a process; a :class:`~stereo_uq.core.errors.SweepWarning` says so), False raises
        :class:`~stereo_uq.core.errors.CurvesDoNotApplyError`.
    calibration_cov : (6, 6) array_like, optional, keyword-only
        The full covariance of the rig's parameters (focal length px, baseline m, cx px, cy px, yaw rad, pitch rad;
        e.g. ``stereo-uq calibrate``'s ``rig_covariance``), correlations included; give this or
        ``calibration_sigma``. Correlated parameters are looked up in the shipped curves (which draw independent
        ones) as the more cautious of independent calibrations whose depth is an affine map of theirs to first order
        (:mod:`stereo_uq.trust.curve_corr`), and swept where that reduction does not hold.
    uncertainty_model : str, dict, path or PerMatchModel, optional, keyword-only
        Each point's pixel noise from a per-match model instead of ``pixel_sigma``/``pixel_cov``: a matcher family
        (``"own"``, ``"sgbm"``, ``"bm"``: the shipped default, fitted on both shipped scenes), the JSON file of
        ``stereo-uq noise --json`` (the model fitted on your map), or a model. Needs ``disparity_map`` (or
        ``edge_distance_px``) and, for a model with texture evidence, ``left_image``.
    left_image : (H, W) or (H, W, 3) array_like, optional, keyword-only
        The left image the matcher saw (grey values 0-255): its texture at each point is evidence.
    gaussian_level : float, keyword-only
        With ``uncertainty_model``: the level at which each point's Gaussian is calibrated (one of the model's
        levels; 0.68 by default, one sigma).

    Returns
    -------
    TriangulationResult
        Bad points are marked (``valid``, ``status``, ``reason``) instead of failing the batch; N = 0 gives an
        empty result. Where a chosen method is undefined (a sigma point with d <= 0), linearisation is used there.
    """
    opts = dict(pixel_cov=pixel_cov, method=method, thresholds=thresholds, calibration_sigma=calibration_sigma,
                edge_distance_px=edge_distance_px, disparity_map=disparity_map,
                screen_min_edge_px=screen_min_edge_px, edge_jump_px=edge_jump_px)
    sigma, cov = legacy_noise_arguments(args, opts, pixel_sigma)  # the old spellings, with a DeprecationWarning
    per_match = None
    if uncertainty_model is not None:
        if sigma is not None or cov is not None:
            raise ValueError("give uncertainty_model (a per-match model) or pixel_sigma / pixel_cov, not both")
        per_match, sigma = _per_match_noise(pixels, rig, uncertainty_model, disparity_map, edge_distance_px,
                                            left_image, edge_jump_px, gaussian_level)
        if screen_min_edge_px is None:  # the evidence needs the map, not a screening distance
            opts["edge_distance_px"] = opts["disparity_map"] = None
    elif left_image is not None:
        raise ValueError("left_image is evidence of uncertainty_model: give uncertainty_model too")
    if calibration_cov is not None:
        if opts["calibration_sigma"] is not None:
            raise ValueError("give calibration_sigma (independent sigmas) or calibration_cov (a full covariance), "
                             "not both")
        opts["calibration_sigma"] = CalibrationSigmas.from_covariance(calibration_cov, "calibration_cov")
    out = _triangulate(pixels, rig, sigma, cov, allow_sweep=allow_sweep, lookup_grid=per_match is not None, **opts)
    return out if per_match is None else replace(out, **per_match)


def _per_match_noise(pixels, rig, spec, disparity_map, edge_distance_px, left_image, jump_px,
                     level) -> tuple[dict, np.ndarray]:
    """``(fields, pixel_sigma)``: the result's fields of a per-match model (each point's pixel sigma, its level-wise
    depth intervals) and the pixel sigmas to propagate (a placeholder of 1 px at invalid points, marked invalid)."""
    from stereo_uq.realdata.conformal import depth_bounds
    from stereo_uq.realdata.levels import LEVELS
    from stereo_uq.realdata.usermodel import point_evidence, resolve_model

    model, what = resolve_model(spec)
    if disparity_map is None and edge_distance_px is None:
        raise ValueError("uncertainty_model needs disparity_map (the matcher's own map) or edge_distance_px")
    if "texture" in model.features and left_image is None:
        raise ValueError(f"uncertainty_model ({what}) uses the left image's texture: give left_image")
    px, st = as_pixels(pixels), as_rig(rig)
    finite = np.isfinite(px).all(axis=1)
    ev = point_evidence(np.where(finite[:, None], px[:, :2], 0.0), disparity_map,
                        left_image if "texture" in model.features else None, jump_px,
                        edge_distance_px=edge_distance_px)
    if "texture" not in model.features:
        ev["texture"] = 0.0
    levels = tuple(sorted(model.table)) if hasattr(model, "table") else LEVELS
    if not any(abs(level - v) < 1e-9 for v in levels):
        raise ValueError(f"gaussian_level = {level!r}: the model gives the levels {levels}")
    d = px[:, 0] - px[:, 2]
    with np.errstate(invalid="ignore"):
        ok = finite & (d > 0)
    sigma_d = model.sigma_px(ev, level)
    bounds = np.stack([np.column_stack(depth_bounds(d, model.half_width_px(ev, v), st.focal_px, st.baseline_m, 0.0))
                       for v in levels], axis=1)
    fields_ = {"uncertainty_model": what, "gaussian_level": float(level),
               "pixel_sigma_px": sigma_px_of(np.where(ok, sigma_d, np.nan)), "depth_interval_levels": levels,
               "depth_interval_m": np.where(ok[:, None, None], bounds, np.nan)}
    return fields_, sigma_px_of(np.where(ok, sigma_d, 1.0))


#: With per-point sigmas from a per-match model, the verdict is looked up once per step of this geometric grid of
#: sigma_d (its upper end): the thresholds in d / sigma_d move little with sigma_d, and every point is judged at its
#: own d / sigma_d against them.
LOOKUP_GRID_RATIO = 1.5


def _triangulate(pixels, rig, sigma, cov, method, thresholds, calibration_sigma, edge_distance_px, disparity_map,
                 screen_min_edge_px, edge_jump_px, allow_sweep, lookup_grid: bool = False) -> TriangulationResult:
    rig, px = as_rig(rig), as_pixels(pixels)
    N = len(px)
    cov = as_pixel_cov(N, sigma, cov)  # (4, 4) when every point shares it: no per-point copies
    cal = CalibrationSigmas.from_mapping(calibration_sigma, "calibration_sigma")
    if method != "auto" and method not in tuple(_METHODS):
        raise ValueError(f"method must be 'auto', 'inverse_depth' or one of {COST_ORDER}, got {method!r}")
    if screen_min_edge_px is None and (edge_distance_px is not None or disparity_map is not None):
        raise ValueError("edge_distance_px / disparity_map need screen_min_edge_px (the screening distance "
                         "stereo-uq noise prints for your matcher)")
    near, dist = (None, None) if screen_min_edge_px is None else screen_near_edges(
        px[:, :2], screen_min_edge_px, edge_distance_px, disparity_map, edge_jump_px)
    finite = np.isfinite(px).all(axis=1)
    with np.errstate(invalid="ignore"):
        ok = finite & (px[:, 0] - px[:, 2] > 0)
    every = N > 0 and bool(ok.all())  # the common case: no copies of the inputs or the outputs
    idx = np.arange(N) if every else np.flatnonzero(ok)
    pv = px if every else px[ok]
    cv = cov if cov.ndim == 2 or every else cov[ok]
    sd = rig.sigma_disparity(cv)
    dsd = rig.disparity(pv) / sd
    fields_ = dict(thresholds_source="none (no valid point)", calibration=cal.describe() if cal.any else "none")
    if idx.size:
        lookup = LOOKUP_GRID_RATIO ** np.ceil(np.log(sd) / np.log(LOOKUP_GRID_RATIO)) if lookup_grid else sd
        groups = regime_groups(thresholds, rig, cv if not lookup_grid else _at(cv, sd, lookup), cal, allow_sweep,
                               sigma_d=lookup, pixels=pv)
        code, trusted, trust = choose_methods(method, groups, dsd)
        model = build_model("rectified", rig.focal_px, rig.baseline_m, rig.cx, rig.cy)
        points = rig.triangulate(pv)
        if cal.any:  # every method on the augmented input (pixels, rig parameters)
            model, pv, cv = calibrated(model, pv, np.broadcast_to(cv, (idx.size, 4, 4)) if cv.ndim == 2 else cv, cal)
        id_mean, id_cov = linearised(model.inverse_depth, pv, cv, jacobian=model.inverse_depth_jacobian)
        mean, C, fell, reasons = propagate_by_code(model, pv, cv, code, idx)
        reason = np.full(idx.size, "", dtype=object)
        if fell.size:  # undefined there (a sigma point with d <= 0): linearisation was used
            reason[fell] = [f"{m} undefined here: linearisation used" for m in _METHODS[code[fell]]]
            code[fell], trusted[fell] = 0, trust["linearised"][fell]
            log.warning("triangulate_with_uncertainty: the chosen method is undefined at %d of %d points (%s); "
                        "linearisation used there", fell.size, N, "; ".join(sorted(reasons)[:3]))
        inv = code == len(COST_ORDER)
        if inv.all():
            mean, C = id_mean, id_cov
        elif inv.any():
            mean[inv], C[inv] = id_mean[inv], id_cov[inv]
        fields_["thresholds_source"] = describe_sources(groups)
        valid_fields = dict(points=points, method_mean=mean, cov=C,
                            method=_METHODS[code], status=_TRUSTED[trusted.view(np.int8)],
                            reason=reason, trusted=trusted, d_over_sigma_d=dsd, inverse_depth_mean=id_mean,
                            inverse_depth_cov=id_cov, valid=np.ones(idx.size, bool))
    else:
        valid_fields = None
    out = valid_fields if every else _scatter(valid_fields, idx, N, finite, px)
    if near is not None:
        _screen(out, near, dist, screen_min_edge_px)
    return TriangulationResult(**out, **fields_)


def _at(cv: np.ndarray, sd: np.ndarray, lookup: np.ndarray) -> np.ndarray:
    """The covariances ``cv`` scaled to the lookup grid's sigma_d (for the regime lookup only)."""
    return cv * ((lookup / sd) ** 2)[:, None, None] if cv.ndim == 3 else cv


def _scatter(valid: dict | None, idx: np.ndarray, N: int, finite: np.ndarray, px: np.ndarray) -> dict:
    """The fields of all N points from those of the valid ones (NaN and ``"invalid"`` elsewhere)."""
    swapped = not idx.size and finite.any() and bool((px[finite, 0] < px[finite, 2]).all())
    if swapped:
        log.warning("triangulate_with_uncertainty: every point has uL < uR (disparity < 0): are the left and right "
                    "pixels swapped? The columns are (uL, vL, uR, vR)")
    neg = "disparity <= 0; left and right swapped?" if swapped else "disparity <= 0"
    out = {k: np.full((N, 3), np.nan) for k in ("points", "method_mean", "inverse_depth_mean")}
    out.update({k: np.full((N, 3, 3), np.nan) for k in ("cov", "inverse_depth_cov")})
    out.update(method=np.full(N, "", dtype=object), status=np.full(N, "invalid", dtype=object),
               reason=np.where(finite, neg, "non-finite pixels").astype(object), trusted=np.zeros(N, bool),
               d_over_sigma_d=np.full(N, np.nan), valid=np.zeros(N, bool))
    for k, v in (valid or {}).items():
        out[k][idx] = v
    return out


def _screen(out: dict, near: np.ndarray, dist: np.ndarray, screen_min_edge_px: float) -> None:
    """Valid points nearer a depth edge than the screening distance: no Gaussian, status ``"screened"`` (an
    invalid point stays ``"invalid"``)."""
    near = near & out["valid"]
    if not near.any():
        return
    out["method"][near], out["status"][near], out["trusted"][near] = "", "screened", False
    out["reason"][near] = [f"near a depth edge: {x:.3g} px < {screen_min_edge_px:g} px" for x in dist[near]]
    for k in ("method_mean", "cov", "inverse_depth_mean", "inverse_depth_cov"):
        out[k][near] = np.nan
    log.info("triangulate_with_uncertainty: %d of %d points within %g px of a depth edge screened (no Gaussian)",
             int(near.sum()), near.size, screen_min_edge_px)
