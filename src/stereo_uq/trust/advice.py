"""``python -m stereo_uq advise``: the depth range in which each propagator is trustworthy for a user's rig.

For the given rectified rig and pixel noise, a quick sweep over d / sigma_d (a
point on the optical axis at each depth) runs the pipeline's own stages in
memory (:mod:`stereo_uq.pipeline.stages`: scene, Monte Carlo on the declared estimand
``d > d_min``, propagation, metrics), so the verdict uses exactly the chapter's
criteria (:mod:`stereo_uq.evaluation.thresholds`):

- trusted while the method's ellipsoid covers at least ``coverage_min`` of the
  samples **and** the Hellinger distance between the exact distribution and its
  Gaussian is at most ``hellinger_max`` (both exist at every point);
- ``KL(MC || method)`` on the estimand is reported, not used for the verdict.

The binding threshold ``t`` becomes a maximum depth ``Z* = f b / (t sigma_d)``;
a second, independent Monte Carlo run (another seed) at ``Z*`` checks the
boundary: the binding criterion must sit at its limit and the other criterion
within its limit, each within 3 combined standard errors.
"""
from __future__ import annotations

import functools

import numpy as np
import pandas as pd

from stereo_uq.evaluation.thresholds import (
    CRITERIA,
    CROSSED,
    CURVE_LEVELS,
    DEFAULT_LIMITS,
    NOWHERE,
    TRUST_CRITERIA,
    UNDEFINED,
    trust_thresholds,
)
from stereo_uq.geometry.calibration_files import check_rig_range
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, check_d_min, sigma_disparity_px
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.propagation.registry import METHODS
from stereo_uq.trust.curve_memo import _memo
from stereo_uq.trust.curves import (
    CALIBRATED_COVERAGE_MAX,
    SCALE_INERT,
    CalibratedKey,
    calibrated_key,
    cautious_thresholds,
    corr_u_range,
    kind_view,
    lookup_thresholds,
    shipped_frame,
    shipped_provenance,
)
from stereo_uq.trust.curve_keys import describe_views
from stereo_uq.trust.sweeps import SWEEP_BLOCK as _BLOCK
from stereo_uq.trust.sweeps import SWEEP_GROUPS as _GROUPS
from stereo_uq.trust.sweeps import sweep, sweep_ratios

__all__ = ["check_limits", "advise", "looked_up", "lookup_applies", "shipped_regime"]

def _tolerance(tol: float) -> str:
    """`` (+- t)`` with two significant digits; nothing where the tolerance is 0 (an exact value)."""
    return f" (+- {tol:.2g})" if tol > 0 else ""


def _passes(v: float, lim: float, tol: float, bad: str) -> bool:
    """Is a criterion's value ``v`` within its limit ``lim``, allowing ``tol`` (``bad``: ``"below"`` or ``"above"``,
    the side that fails, :data:`~stereo_uq.evaluation.thresholds.CRITERIA`)?"""
    return (v >= lim - tol) if bad == "below" else (v <= lim + tol)


def _check(row: pd.Series, limits: dict, binding: str | None, status: str,
           criteria=TRUST_CRITERIA, interp_tol: float = 0.0) -> tuple[bool, str]:
    """Does an independent point at the boundary agree with the verdict? ``(ok, what was compared)``.

    Crossed: the binding criterion sits at its limit and every other one within its limit. Trusted nowhere:
    the binding criterion fails its limit there (the others are reported, whatever they show). Trusted over
    the whole range: every criterion within its limit. Each comparison allows 3 combined standard errors and,
    for a value with no Monte Carlo error (a closed form), the rounding of an exact tie; the binding criterion at
    a crossing also ``interp_tol``, the error of the sweep's linear interpolation of its crossing
    (:func:`_interpolation_tolerance`): an exact value at an interpolated threshold is at its limit only to that."""
    notes, ok = [], bool(row["method_valid"])
    for crit in (c for c in TRUST_CRITERIA if c in criteria):
        col, se, bad, _ = CRITERIA[crit]
        v, s, lim = float(row[col]), float(row[se]), limits[crit]
        tol = max(3 * np.sqrt(2) * s, 1e-9 * max(1.0, abs(lim)))  # the sweep's point and the check: same samples
        pm = _tolerance(3 * np.sqrt(2) * s)
        within = _passes(v, lim, tol, bad)
        if crit == binding and status == CROSSED:
            good = abs(v - lim) <= max(tol, interp_tol)
            pm = _tolerance(max(3 * np.sqrt(2) * s, interp_tol))
            notes.append(f"{crit} {v:.3g} at its limit {lim:g}{pm}")
        elif crit == binding and status == NOWHERE:
            good = (v < lim + tol) if bad == "below" else (v > lim - tol)
            notes.append(f"{crit} {v:.3g} fails its limit {lim:g}{pm}" if good else
                         f"{crit} {v:.3g} passes its limit {lim:g}{pm}, so the method would be trusted there")
        elif status == NOWHERE:
            good = True  # not the binding criterion: what it shows does not decide the verdict
            notes.append(f"{crit} {v:.3g} {'within' if within else 'beyond'} its limit {lim:g}{pm} (not binding)")
        else:
            good = within
            notes.append(f"{crit} {v:.3g} {'within' if within else 'beyond'} its limit {lim:g}{pm}")
        ok &= bool(good)
    return ok, "; ".join(notes)


def _interpolation_tolerance(metrics: pd.DataFrame | None, method: str, criterion: str, k: float,
                             limit: float) -> float:
    """How far the sweep's linear interpolation of a crossing can put the criterion from its limit: the
    quadratic through the three swept points nearest the threshold ``k``, evaluated at ``k``, against the limit
    (where linear interpolation puts it exactly); 0 without the sweep's metrics."""
    if metrics is None or criterion not in CRITERIA:
        return 0.0
    col = CRITERIA[criterion][0]
    g = metrics[(metrics["method"] == method) & metrics["method_valid"].astype(bool)]
    x, y = g["d_over_sigma_d"].to_numpy(dtype=float), g[col].to_numpy(dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if x.size < 3 or not np.isfinite(k):
        return 0.0
    near = np.argsort(np.abs(np.log(x) - np.log(k)))[:3]
    t = np.log(x[near])
    if np.ptp(t) == 0:
        return 0.0
    coef = np.polyfit(t, y[near], 2)
    return float(abs(np.polyval(coef, np.log(k)) - limit))


def check_limits(coverage_min: float, level: float) -> None:
    """Refuse a coverage limit that the ellipsoid's own level makes unreachable for a calibrated Gaussian."""
    if coverage_min > level:
        raise ValueError(f"--coverage-min {coverage_min:g} exceeds --coverage-level {level:g}: the {100 * level:g} % "
                         "ellipsoid of even the exact Gaussian covers only that share, so the criterion could be met "
                         "only by an over-wide region; lower --coverage-min or raise --coverage-level")


def _checked_inputs(focal_px, baseline_m, sigma_px, corr_u, methods, d_min_px) -> tuple[list, float]:
    """The rig, noise, methods and estimand of a question, checked with errors naming the flags;
    ``(methods, d_min_px)``."""
    for flag, v in (("--focal-px", focal_px), ("--baseline-m", baseline_m), ("--sigma-px", sigma_px)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{flag} must be a finite number > 0, got {v!r}")
    check_rig_range(focal_px, baseline_m, ("--focal-px", "--baseline-m"))
    if not -1 < corr_u < 1:
        raise ValueError(f"--corr-u must lie in (-1, 1), got {corr_u!r}")
    methods = list(methods or METHODS)
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ValueError(f"unknown method(s) {unknown}; known: {sorted(METHODS)}")
    return methods, check_d_min(d_min_px, "--d-min-px")


def _noise_models(curves: pd.DataFrame) -> frozenset:
    """The noise models the curves hold (unique first: iterating an Arrow string column row by row is slow)."""
    return frozenset(curves["noise_model"].unique())


def lookup_applies(corr_u: float, level: float, d_min_px: float, sigma_d: float, calibration=None,
                   noise_model: str = "gaussian", focal_px: float | None = None,
                   baseline_m: float | None = None, coverage_min: float = DEFAULT_LIMITS["coverage"],
                   off_axis: bool = False) -> str:
    """Why the shipped curves cannot answer (an empty string where they can). With calibration sigmas the rig
    (``focal_px``, ``baseline_m``) is needed: the calibrated curves are keyed by ratios of them
    (:func:`stereo_uq.trust.curves.calibrated_key`), and they answer for coverage limits up to
    :data:`~stereo_uq.trust.curves.CALIBRATED_COVERAGE_MAX`."""
    cal = CalibrationSigmas.from_mapping(calibration)
    curves = shipped_frame()
    if cal.any:
        if noise_model != "gaussian":
            return f"calibration uncertainty ({cal.describe()}) with {noise_model} pixel noise"
        why = ("the rig is not given" if focal_px is None or baseline_m is None else
               calibrated_key(curves, cal, focal_px, baseline_m, sigma_d, corr_u).why
               or (calibrated_key(curves, cal, focal_px, baseline_m, sigma_d, corr_u, off_axis=True).why
                   if off_axis and cal.sigma_focal_px > 0 else ""))
        if not why and coverage_min > CALIBRATED_COVERAGE_MAX:
            why = (f"coverage_min = {coverage_min:g} > {CALIBRATED_COVERAGE_MAX:g}: nearer the nominal level the "
                   "calibrated curves' bounds are not measured to hold")
        if why:
            return f"calibration uncertainty ({cal.describe()}): {why}"
    held = _memo(_noise_models, curves)
    if noise_model not in held:
        return f"noise model {noise_model}: the curves hold {sorted(held)}"
    lo, hi = corr_u_range(curves, noise_model)
    if not lo - 1e-12 <= corr_u <= hi + 1e-12:
        return f"corr_u = {corr_u:g}: the curves of {noise_model} hold corr_u in [{lo:g}, {hi:g}]"
    if not any(abs(level - v) < 1e-9 for v in CURVE_LEVELS):
        return f"level {level:g}: the curves hold the levels {list(CURVE_LEVELS)}"
    if d_min_px / sigma_d > 1:
        return (f"d_min / sigma_d = {d_min_px / sigma_d:.3g} > 1: the estimand then removes mass near the "
                "thresholds, and the curves are for d_min well below them")
    return ""


def shipped_regime(focal_px: float, baseline_m: float, sigma_d: float, corr_u: float = 0.0,
                   calibration=None, off_axis: bool = False) -> tuple[pd.DataFrame | None, str]:
    """The regime table (:func:`~stereo_uq.evaluation.thresholds.trust_thresholds` rows) of the shipped curves at the
    chapter's limits and level for Gaussian pixel noise of this correlation and, with ``calibration`` sigmas, the
    calibrated curves of this rig, with where it came from; ``(None, why)`` where the curves cannot answer.
    ``off_axis``: for points whose focal-length error is a lateral error (:data:`~stereo_uq.trust.curves.LATERAL_ON_AXIS`),
    the more cautious of the on- and off-axis scale sets (:func:`~stereo_uq.trust.curves.cautious_thresholds`)."""
    cal = CalibrationSigmas.from_mapping(calibration)
    why = lookup_applies(corr_u, 0.95, DEFAULT_D_MIN_PX, sigma_d, cal, focal_px=focal_px, baseline_m=baseline_m,
                         off_axis=off_axis)
    if why:
        return None, why
    if not cal.any:
        return _shipped_regime(corr_u, 0.0, 4), "the curves shipped with stereo_uq (looked up)"
    key = calibrated_key(shipped_frame(), cal, focal_px, baseline_m, sigma_d)
    scale = f", sqrt((sigma_f/f)^2 + (sigma_b/b)^2) = {key.scale_ratio:.3g}" if key.scale_ratio else ""
    off = off_axis and key.scale_ratio > SCALE_INERT
    kinds = f"; the more cautious of {describe_views(key.views)}" if len(key.views) > 1 else ""
    # correlated parameters: the more cautious of their independent brackets (curve_corr)
    table = functools.reduce(cautious_thresholds, (
        _shipped_regime(0.0, round(k.yaw_ratio, 6), k.input_dim, round(k.scale_ratio, 7),
                        off_axis and k.scale_ratio > SCALE_INERT, k.views) for k in key.brackets or (key,)))
    return (table, "the calibrated curves shipped with stereo_uq (looked up at "
            f"f sigma_yaw / sigma_d = {key.yaw_ratio:.3g}{scale}, n = {key.input_dim} inputs"
            + ("; off the axis, the more cautious of the on- and off-axis scale sets" if off else "") + kinds
            + (f"; correlated parameters: the more cautious of {len(key.brackets)} independent calibrations, scale "
               f"ratios {min(k.scale_ratio for k in key.brackets):.3g} to {key.scale_ratio:.3g} "
               "(stereo_uq.trust.curve_corr)" if key.brackets else "") + ")")


@functools.lru_cache(maxsize=32)
def _shipped_regime(corr_u: float, yaw_ratio: float, input_dim: int, scale_ratio: float = 0.0,
                    off_axis: bool = False, views: tuple = ((0.0, False),)) -> pd.DataFrame:
    return _calibrated_lookup(shipped_frame(), DEFAULT_LIMITS["coverage"], DEFAULT_LIMITS["hellinger"], 0.95, corr_u,
                              "gaussian", CalibratedKey(yaw_ratio, input_dim, "", scale_ratio, views), off_axis)


def _calibrated_lookup(curves, coverage_min, hellinger_max, level, corr_u, noise_model, key, off_axis: bool):
    """:func:`~stereo_uq.trust.curves.lookup_thresholds` at a calibrated key; ``off_axis`` (with a scale ratio): the
    more cautious of the on- and off-axis scale sets; with more than one kind of sets in the key's ``views`` (cx
    twins, baseline sets), the more cautious of their answers (:func:`~stereo_uq.trust.curves.cautious_thresholds`)."""
    if key.brackets:  # correlated parameters: the more cautious of their independent brackets (curve_corr)
        return functools.reduce(cautious_thresholds, (
            _calibrated_lookup(curves, coverage_min, hellinger_max, level, corr_u, noise_model, k, off_axis)
            for k in key.brackets))
    kw = dict(yaw_ratio=key.yaw_ratio, input_dim=key.input_dim, scale_ratio=key.scale_ratio)
    thr = None
    for cx, baseline in key.views:
        table = kind_view(curves, cx, baseline)
        t = lookup_thresholds(table, coverage_min, hellinger_max, level, corr_u, noise_model, **kw)
        if off_axis and key.scale_ratio > SCALE_INERT and not baseline:  # the baseline's error is along the ray
            t = cautious_thresholds(t, lookup_thresholds(table, coverage_min, hellinger_max, level, corr_u,
                                                         noise_model, off_axis=True, **kw))
        thr = t if thr is None else cautious_thresholds(thr, t)
    return thr


def looked_up(focal_px: float, baseline_m: float, sigma_px: float, methods, coverage_min: float,
              hellinger_max: float, level: float = 0.95, corr_u: float = 0.0,
              noise_model: str = "gaussian", calibration=None,
              off_axis: bool = False) -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """:func:`advise`'s table from the shipped curves (:mod:`stereo_uq.trust.curves`), without a Monte Carlo run:
    ``(verdict, thresholds, provenance)``; the ``check_*`` columns are empty (``advise --verify`` fills them).
    ``corr_u`` is interpolated between the tabulated correlations; ``noise_model`` is a
    :attr:`stereo_uq.geometry.noise.NoiseModel.key` of the table (``sigma_px`` is then the model's scale); with
    ``calibration`` sigmas, the calibrated curves at this rig's yaw ratio and input dimension
    (:func:`stereo_uq.trust.curves.calibrated_key`; :func:`lookup_applies` says whether they answer); ``off_axis``:
    a point whose focal-length error is a lateral error there, the more cautious of the on- and off-axis scale sets."""
    check_limits(coverage_min, level)
    curves, prov = shipped_frame(), shipped_provenance()
    key = CalibratedKey(0.0, 4, "")
    cal = CalibrationSigmas.from_mapping(calibration)
    if cal.any:
        key = calibrated_key(curves, cal, focal_px, baseline_m, sigma_disparity_px(sigma_px, corr_u), corr_u,
                             off_axis=off_axis and cal.sigma_focal_px > 0)
        if key.why:
            raise ValueError(f"calibration uncertainty ({cal.describe()}): {key.why}")
    thr = _calibrated_lookup(curves, coverage_min, hellinger_max, level, corr_u, noise_model, key, off_axis)
    thr = thr[thr["method"].isin(methods)].reset_index(drop=True)  # the whole table looked up: its memo is shared
    v = thr[thr["criterion"] == "verdict"].set_index("method")
    fb, sd = focal_px * baseline_m, sigma_disparity_px(sigma_px, corr_u)
    out = [{**_in_depth(m, v.loc[m], fb, sd), "check_coverage": np.nan, "check_hellinger": np.nan,
            "check_kl_nats": np.nan, "check_consistent": None, "check_note": ""} for m in methods]
    return pd.DataFrame(out), thr, prov


def _in_depth(method: str, v: pd.Series, fb: float, sd: float) -> dict:
    """A method's verdict row (of :func:`stereo_uq.evaluation.thresholds.trust_thresholds`) as depths: the rule
    ``Z* = f b / (k sigma_d)``, its interval (the interval of ``k`` reversed) and what binds."""
    if v["status"] == UNDEFINED:  # no Gaussian at any point of the sweep: no depth, no threshold
        return {"method": method, "max_depth_m": np.nan, "max_depth_low_m": np.nan, "max_depth_high_m": np.nan,
                "d_over_sigma_d_min": np.nan, "binding_criterion": "", "status": v["status"]}
    return {"method": method, "max_depth_m": fb / (v["threshold"] * sd),
            "max_depth_low_m": fb / (v["threshold_high"] * sd),
            "max_depth_high_m": fb / (v["threshold_low"] * sd), "d_over_sigma_d_min": v["threshold"],
            "binding_criterion": v["role"].split(": ", 1)[1], "status": v["status"]}


def advise(focal_px: float, baseline_m: float, sigma_px: float, corr_u: float = 0.0, methods=None,
           samples: int = 200_000, coverage_min: float = DEFAULT_LIMITS["coverage"],
           hellinger_max: float = DEFAULT_LIMITS["hellinger"], kl_max: float = DEFAULT_LIMITS["kl"],
           level: float = 0.95, seed: int = 1, d_min_px: float = DEFAULT_D_MIN_PX, n_ratios: int = 32,
           ratio_range=(60.0, 3.0), calibration=None, noise=None,
           axis_offset: float = 0.0) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per method: the largest trusted depth (metres) with its interval, and an independent boundary check.

    With ``calibration`` sigmas (:class:`stereo_uq.propagation.calibrated.CalibrationSigmas` or its mapping) the sweep
    draws a rig for every sample and each method propagates the augmented input (pixels, parameters): the
    covariances judged include the calibration uncertainty, and the Hellinger criterion compares each
    Gaussian with the ensemble's density, the mixture over rigs of the exact density given the rig
    (:mod:`stereo_uq.groundtruth.ensemble`, estimated on its first
    :data:`~stereo_uq.groundtruth.ensemble.ENSEMBLE_HELLINGER_SAMPLES` samples per point).

    Parameters
    ----------
    focal_px : float
        Focal length, px.
    baseline_m : float
        Baseline, m.
    sigma_px : float
        Pixel noise standard deviation, px (a non-Gaussian ``noise`` model's scale).
    corr_u : float
        The uL-uR correlation of the pixel noise.
    methods : sequence of str, optional
        Propagators to judge (default every one).
    samples : int
        Monte Carlo samples per sweep point.
    coverage_min, hellinger_max, kl_max : float
        The trust limits: the least coverage of the ``level`` ellipsoid, the largest Hellinger distance
        (dimensionless) and the largest KL divergence (nats).
    level : float
        The ellipsoid's nominal probability.
    seed : int
        The Monte Carlo seed.
    d_min_px : float
        The declared estimand's least disparity, px.
    n_ratios : int
        Sweep points in ``d / sigma_d``.
    ratio_range : tuple of float
        The swept ``d / sigma_d`` (dimensionless), from near to far.
    calibration : mapping or CalibrationSigmas, optional
        Calibration sigmas (px, m, deg).
    noise : NoiseModel, optional
        The pixel noise model (default Gaussian).
    axis_offset : float
        The points at ``a = (u_R - c_x) / f`` in the right image (dimensionless; 0: on the axis), where the yaw's
        offset and the focal length's lateral error act as they do there.

    Returns
    -------
    verdict : pandas.DataFrame
        One row per method: ``max_depth_m`` with ``max_depth_low_m``/``max_depth_high_m``,
        ``d_over_sigma_d_min``, ``binding_criterion``, ``status``, the check's metrics
        (``check_coverage``, ``check_hellinger``, ``check_kl_nats``) and ``check_consistent``.
    thresholds : pandas.DataFrame
        :func:`stereo_uq.evaluation.thresholds.trust_thresholds` of the sweep (every criterion).

    Raises
    ------
    ValueError
        For impossible inputs (non-positive focal length, baseline, noise or d_min; ``|corr_u| >= 1``;
        unknown method; too few samples).
    """

    methods, d_min_px = _checked_inputs(focal_px, baseline_m, sigma_px, corr_u, methods, d_min_px)
    check_limits(coverage_min, level)
    _check_samples(samples)
    cal = CalibrationSigmas.from_mapping(calibration)
    limits = {"coverage": coverage_min, "hellinger": hellinger_max, "kl": kl_max}
    criteria = tuple(CRITERIA)
    ratios = sweep_ratios(ratio_range, n_ratios, sigma_disparity_px(sigma_px, corr_u), d_min_px)
    kw = dict(calibration=cal, noise=noise, axis_offset=float(axis_offset))
    metrics = sweep(focal_px, baseline_m, sigma_px, ratios, corr_u, methods, samples, seed, level, d_min_px, **kw)
    thr = trust_thresholds(metrics, limits, criteria=criteria)
    verdict = thr[thr["criterion"] == "verdict"].set_index("method")
    # the independent check: one point per method at its boundary, every method at every point, another seed
    return _boundary_check(focal_px, baseline_m, sigma_px, corr_u, methods, verdict, limits, criteria, samples,
                           seed + 1, level, d_min_px, metrics=metrics, **kw), thr


def _boundary_check(focal_px, baseline_m, sigma_px, corr_u, methods, verdict: pd.DataFrame, limits: dict, criteria,
                    samples: int, seed: int, level: float, d_min_px: float, metrics=None, **kw) -> pd.DataFrame:
    """:func:`advise`'s table: per method its verdict (``verdict``, indexed by method) in depths, and a fresh
    Monte Carlo run at each method's boundary that checks it (:func:`_check`)."""
    fb, sd = focal_px * baseline_m, sigma_disparity_px(sigma_px, corr_u)
    defined = [m for m in methods if verdict.loc[m, "status"] != UNDEFINED]
    t_star = verdict.loc[defined, "threshold"].to_numpy(dtype=float)
    check = sweep(focal_px, baseline_m, sigma_px, t_star, corr_u, defined, samples, seed, level, d_min_px,
                  **kw) if defined else None
    out = []
    for name in methods:
        depth = _in_depth(name, verdict.loc[name], fb, sd)
        if name not in defined:  # nothing to check: the method gives no Gaussian on this input
            out.append({**depth, "check_coverage": np.nan, "check_hellinger": np.nan, "check_kl_nats": np.nan,
                        "check_consistent": None, "check_note": "undefined on this input at every point of the "
                                                                "sweep: no Gaussian to check"})
            continue
        row = check[check["method"] == name].iloc[defined.index(name)]
        binding = depth["binding_criterion"]
        interp = _interpolation_tolerance(metrics, name, binding, float(verdict.loc[name, "threshold"]),
                                          limits.get(binding, np.nan)) if depth["status"] == CROSSED else 0.0
        ok, note = _check(row, limits, binding, depth["status"], criteria, interp)
        out.append({**depth, "check_coverage": row["coverage"], "check_hellinger": row["hellinger_exact"],
                    "check_kl_nats": row["kl_mc_method_nats"], "check_consistent": ok, "check_note": note})
    return pd.DataFrame(out)


def _check_samples(samples: int) -> None:
    """Enough Monte Carlo samples for the jackknife's groups of blocks (the sweep's and --verify's)."""
    if samples < _GROUPS * _BLOCK:
        raise ValueError(f"--samples must be at least {_GROUPS * _BLOCK} ({_GROUPS} jackknife groups of {_BLOCK}), "
                         f"got {samples}")
