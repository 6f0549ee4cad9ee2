"""Measuring the trust curves: coverage at each tabulated level and the exact Hellinger distance against
d / sigma_d (:func:`measure_curves`), on the curve rig (:data:`CURVE_RIG`).

Layer: trust. The shipped curves record the SHA-256 of this module and its import closure
(:func:`stereo_uq.trust.curves.measuring_code_sha256`): the lookup (:mod:`stereo_uq.trust.curves`) and the
invariance study (:mod:`stereo_uq.trust.curve_study`) are outside it, so editing them does not make the shipped
curves stale.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.evaluation.diagnostics import coverage_se, sample_diagnostics
from stereo_uq.evaluation.thresholds import CURVE_LEVELS, level_column
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, sigma_disparity_px
from stereo_uq.geometry.noise import GAUSSIAN, pixel_covariance
from stereo_uq.groundtruth import blocks
from stereo_uq.groundtruth.ensemble import RigEnsemble
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.pipeline.metrics_stage import Gaussians
from stereo_uq.pipeline.scenes import rig_groups
from stereo_uq.propagation.calibrated import PARAMETERS, CalibrationSigmas, calibrated
from stereo_uq.propagation.methods import method_call, propagate_points
from stereo_uq.propagation.registry import METHODS, SIGMA_POINT_METHODS
from stereo_uq.trust.sweeps import sweep_scene

__all__ = ["measure_curves", "INERT_SIGMAS", "inert_added", "CURVE_RIG"]

#: The rig and noise the curves are measured on (any rectified rig gives the same curves in d / sigma_d).
CURVE_RIG = dict(focal_px=718.856, baseline_m=0.5372, sigma_px=0.5)


#: Stand-ins for the rig parameters a calibration adds besides the ones it draws (:func:`inert_added`): sigmas so
#: small that they change no distribution, only the input's dimension ``n`` (the sigma-point methods place their
#: points at ``sqrt(n)`` sigma); in the order they are added.
INERT_SIGMAS = (("sigma_cy_px", 1e-6), ("sigma_pitch_deg", 1e-9), ("sigma_cx_px", 1e-6), ("sigma_focal_px", 1e-6),
                ("sigma_baseline_m", 1e-9), ("sigma_yaw_deg", 1e-9))


def inert_added(calibration, input_dim: int) -> CalibrationSigmas:
    """``calibration`` with inert parameters (:data:`INERT_SIGMAS`) added until the augmented input has
    ``input_dim`` dimensions (4 pixels and the active parameters)."""
    cal = CalibrationSigmas.from_mapping(calibration)
    sig = cal.as_dict()
    spare = [(k, v) for k, v in INERT_SIGMAS if not sig[k] > 0]
    need = int(input_dim) - 4 - len(cal.active)
    if not 0 <= need <= len(spare):
        raise ValueError(f"input_dim {input_dim}: {cal.describe()} has {4 + len(cal.active)} input dimensions and at "
                         f"most {4 + len(PARAMETERS)} are possible")
    return CalibrationSigmas.from_mapping({**sig, **dict(spare[:need])})


def measure_curves(ratios, samples: int, seed: int, methods=None, levels=CURVE_LEVELS,
                   d_min_px: float = DEFAULT_D_MIN_PX, block_size: int = 65536, corr_u: float = 0.0,
                   corr_v: float = 0.0, v_scale: float = 1.0, sigma_px: float | None = None, noise=None,
                   stream: str = "regime_curves", calibration=None, input_dims=None,
                   yaw_ratio: float = 0.0, scale_ratio: float = 0.0, axis_offset: float = 0.0,
                   cx_ratio: float = 0.0, scale_parameter: str = "focal") -> pd.DataFrame:
    """Coverage at every level and the exact Hellinger distance, with standard errors, of each method on
    on-axis points at the given ``d / sigma_d`` (table ``regime_curves``).

    ``corr_u``, ``corr_v``: the uL-uR and vL-vR noise correlations; ``v_scale``: sigma_v / sigma_u
    (anisotropic pixel noise); ``sigma_px``: sigma_u (default: the one that keeps the curve rig's
    ``sigma_d``, so that ``d_min / sigma_d`` is the same for every ``corr_u``); ``noise``: an elliptical
    :class:`stereo_uq.geometry.noise.NoiseModel` (default Gaussian; ``sigma_px`` is its scale, ``d / sigma_d`` the
    scale's, and the propagators get its covariance); ``stream``: the name the samples' seed is drawn
    from (:func:`stereo_uq.groundtruth.seeding.scenario_seed`).

    ``calibration``, ``yaw_ratio``, ``scale_ratio``: rig-parameter sigmas, a yaw sigma given as
    ``f sigma_psi / sigma_d`` and a focal-length sigma given as ``sigma_f / f`` (the key
    ``sqrt((sigma_f / f)^2 + (sigma_b / b)^2)`` of the calibrated curves, :mod:`stereo_uq.trust.curves`), that
    the Monte Carlo draws for every sample (Gaussian pixel noise only; the
    Hellinger distance is then the ensemble's, :mod:`stereo_uq.groundtruth.ensemble`, on every sample: the
    pipeline's scenarios judge it on their first 65536, which left the shipped calibrated thresholds a standard
    error of 0.003 in H, issue 36); ``input_dims``: the dimensions
    ``n`` of the augmented input the methods propagate (default ``4 +`` the active parameters), each made up by
    inert parameters (:func:`inert_added`): the sigma-point methods depend on ``n``, the others do not and are
    measured once; a dimension below ``4 +`` the active parameters is skipped. The table's ``input_dim``,
    ``yaw_ratio`` (``f sigma_psi / sigma_d``) and ``scale_ratio`` columns say which.

    ``axis_offset``: the points at ``a = (u_R - c_x) / f`` in the right image instead of on the axis, the yaw then
    drawn so that the per-point key ``f (1 + a^2) sigma_psi / sigma_d`` is ``yaw_ratio``: off the axis the focal
    length's error moves the depth but not X, a lateral error that pixel noise alone does not see (column
    ``axis_offset``).

    ``cx_ratio``: the principal point drawn too, ``sigma_cx = cx_ratio sigma_d`` (px): it moves X alone, at the
    nominal depth, which the sigma-point methods' points along it see and the truth does not (the twin sets of the
    calibrated curves, column ``cx_ratio``: this key, 0 where the set is not keyed by cx, which ``calibration`` may
    still draw within its bound, :data:`stereo_uq.trust.curves.CALIBRATION_BOUNDS`).

    ``scale_parameter``: which parameter the scale ratio draws, ``"focal"`` (``sigma_f / f = scale_ratio``) or
    ``"baseline"`` (``sigma_b / b``): on the axis both scale the depth alike, but the baseline scales X and Y with it
    (the point moves along its ray) and the focal length does not (column ``baseline_share``, ``(sigma_b / b)^2`` over
    the scale ratio squared: 0 for the focal length, 1 for the baseline)."""
    methods = list(methods or METHODS)
    noise = GAUSSIAN if noise is None else noise
    if not noise.elliptical:
        raise ValueError(f"the curves need the exact density: {noise.describe()} has none")
    if not v_scale > 0:
        raise ValueError(f"v_scale must be > 0, got {v_scale}")
    if sigma_px is None:  # the curve rig's sigma_d at every corr_u
        sigma_px = CURVE_RIG["sigma_px"] * sigma_disparity_px(1.0) / sigma_disparity_px(1.0, corr_u)
    s_u = float(sigma_px)
    a = float(axis_offset)
    scene = sweep_scene(CURVE_RIG["focal_px"], CURVE_RIG["baseline_m"], s_u, ratios, corr_u,
                        lateral_m=CURVE_RIG["baseline_m"] if a else 0.0, axis_offset=a)
    (rows, model), = rig_groups(scene)
    pids = scene["point_id"].to_numpy()
    mu = scene[["uL_px", "vL_px", "uR_px", "vR_px"]].to_numpy(dtype=float)
    cov = np.ascontiguousarray(pixel_covariance(np.full(len(mu), s_u), corr_u, corr_v))
    cov[:, [1, 3], :] *= v_scale
    cov[:, :, [1, 3]] *= v_scale
    cov_prop = cov if noise.is_gaussian else noise.propagation_covariance(cov)[0]
    sd = float(scene["sigma_disparity_px"].iloc[0])
    phys = _drawn(calibration, sd, a, yaw_ratio, scale_ratio, scale_parameter, cx_ratio)
    if phys.any and not noise.is_gaussian:
        raise ValueError(f"calibration uncertainty is drawn with Gaussian pixel noise only, not {noise.describe()}")
    dims = [int(n) for n in (input_dims or [4 + len(phys.active)]) if int(n) >= 4 + len(phys.active)]
    if not dims:
        raise ValueError(f"input_dims {list(input_dims)}: {phys.describe()} needs at least {4 + len(phys.active)}")
    gauss = _gaussians(model, mu, cov_prop, pids, phys, dims, methods)
    g = gauss.for_diagnostics()
    model_mc, mu_mc, cov_mc = calibrated(model, mu, cov, phys)
    plan = blocks.iter_blocks(mu_mc, cov_mc, samples, scenario_seed(seed, stream), min(block_size, samples),
                              point_ids=pids, noise=noise)
    exact = RigEnsemble(model.rectified, phys) if phys.any else model.rectified
    d = sample_diagnostics(model_mc.conditioned(d_min_px), plan, g, level=0.95, exact=exact, d_min_px=d_min_px,
                           levels=levels)
    yaw_ratio = float(np.radians(phys.sigma_yaw_deg) * CURVE_RIG["focal_px"] * (1 + a * a) / sd) \
        if phys.sigma_yaw_deg > 1e-6 else 0.0
    s_b = phys.sigma_baseline_m / CURVE_RIG["baseline_m"]
    scale = float(np.hypot(phys.sigma_focal_px / CURVE_RIG["focal_px"], s_b))
    scale = scale if scale > 1e-5 else 0.0  # the inert stand-ins (INERT_SIGMAS) are no scale
    share = float(s_b**2 / scale**2) if scale else 0.0
    parts = []
    for k in gauss.keys:
        v = gauss.valid[k]
        df = pd.DataFrame({"method": k[0], "variant": k[1], "d_over_sigma_d": scene["d_over_sigma_d"].to_numpy(),
                           "method_valid": v, "samples": d["n"], "input_dim": k[2], "yaw_ratio": yaw_ratio,
                           "scale_ratio": scale, "axis_offset": a, "cx_ratio": float(cx_ratio),
                           "baseline_share": share})
        for j, lev in enumerate(levels):
            c = d["coverage_at"][k][:, j]
            df[level_column(lev)] = np.where(v, c, np.nan)
            df[level_column(lev, True)] = np.where(v, coverage_se(c, d["n"]), np.nan)
        df["hellinger_exact"] = np.where(v, d["hellinger"][k], np.nan)
        df["hellinger_exact_se"] = np.where(v, d["hellinger_se"][k], np.nan)
        parts.append(df)
    out = pd.concat(parts, ignore_index=True)
    out["d_min_over_sigma_d"] = d_min_px / float(scene["sigma_disparity_px"].iloc[0])
    return out.assign(noise_model=noise.key, corr_u=float(corr_u))


def _drawn(calibration, sd: float, a: float, yaw_ratio: float, scale_ratio: float, scale_parameter: str,
           cx_ratio: float) -> CalibrationSigmas:
    """The rig-parameter sigmas a curve set draws (:func:`measure_curves`' arguments): ``calibration`` and the keyed
    ones given as ratios, on the curve rig (``sd`` its sigma_d, px; ``a`` the points' offset)."""
    phys = CalibrationSigmas.from_mapping(calibration)
    if yaw_ratio:
        phys = CalibrationSigmas.from_mapping({**phys.as_dict(),
                                               "sigma_yaw_deg": float(np.degrees(yaw_ratio * sd / CURVE_RIG["focal_px"]
                                                                                 / (1 + a * a)))})
    if scale_parameter not in ("focal", "baseline"):
        raise ValueError(f"scale_parameter must be 'focal' or 'baseline', got {scale_parameter!r}")
    if scale_ratio:
        phys = CalibrationSigmas.from_mapping({**phys.as_dict(), **(
            {"sigma_focal_px": scale_ratio * CURVE_RIG["focal_px"]} if scale_parameter == "focal"
            else {"sigma_baseline_m": scale_ratio * CURVE_RIG["baseline_m"]})})
    if cx_ratio:
        phys = CalibrationSigmas.from_mapping({**phys.as_dict(), "sigma_cx_px": float(cx_ratio) * sd})
    return phys


def _gaussians(model, mu, cov, pids, phys: CalibrationSigmas, dims, methods) -> Gaussians:
    """Every method's Gaussians keyed ``(method, "default", n)`` for each input dimension ``n`` (the calibration
    ``phys`` made up to ``n`` by inert parameters); a method that does not depend on ``n`` is propagated once."""
    gauss = Gaussians({}, {}, {}, {})
    for n in dims:
        model_n, mu_n, cov_n = calibrated(model, mu, cov, inert_added(phys, n))
        for m in sorted(methods):  # the order of Gaussians.from_tables
            key = (m, "default", n)
            if m not in SIGMA_POINT_METHODS and n != dims[0]:  # the same Gaussian at every n
                first = (m, "default", dims[0])
                gauss.mean[key], gauss.cov[key] = gauss.mean[first], gauss.cov[first]
                gauss.valid[key], gauss.representation[key] = gauss.valid[first], gauss.representation[first]
                continue
            fn, func, kw, rep = method_call(model_n, m)
            mean_y, cov_y, _, failure = propagate_points(fn, func, mu_n, cov_n, kw, pids, m, repeats=0, warn=False)
            gauss.mean[key], gauss.cov[key], gauss.valid[key], gauss.representation[key] = (mean_y, cov_y,
                                                                                            failure == "", rep)
    return gauss
