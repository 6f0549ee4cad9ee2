"""The curve study: measuring the trust curves (coverage at each tabulated level and the exact Hellinger
distance against d / sigma_d, :func:`measure_curves`) and bounding what the lookup ignores
(:func:`invariance_table`); :mod:`stereo_uq.trust.curves` looks the shipped ones up."""
from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.core.grid import grid_index
from stereo_uq.evaluation.diagnostics import coverage_se, sample_diagnostics
from stereo_uq.evaluation.thresholds import CROSSED, CURVE_LEVELS, TRUST_CRITERIA, level_column
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, sigma_disparity_px
from stereo_uq.geometry.noise import GAUSSIAN, pixel_covariance
from stereo_uq.groundtruth import blocks
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.pipeline.metrics_stage import Gaussians
from stereo_uq.groundtruth.ensemble import ENSEMBLE_HELLINGER_SAMPLES, RigEnsemble
from stereo_uq.pipeline.scenes import rig_groups
from stereo_uq.propagation.calibrated import PARAMETERS, CalibrationSigmas, calibrated
from stereo_uq.propagation.methods import method_call, propagate_points
from stereo_uq.propagation.registry import METHODS, SIGMA_POINT_METHODS
from stereo_uq.trust.curves import CALIBRATION_BOUNDS, CURVE_RIG, curves_at, lookup_thresholds
from stereo_uq.trust.sweeps import sweep_scene

__all__ = ["measure_curves", "threshold_shifts", "invariance_table", "INVARIANCE_LIMITS", "INERT_SIGMAS", "inert_added"]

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
                   yaw_ratio: float = 0.0) -> pd.DataFrame:
    """Coverage at every level and the exact Hellinger distance, with standard errors, of each method on
    on-axis points at the given ``d / sigma_d`` (table ``regime_curves``).

    ``corr_u``, ``corr_v``: the uL-uR and vL-vR noise correlations; ``v_scale``: sigma_v / sigma_u
    (anisotropic pixel noise); ``sigma_px``: sigma_u (default: the one that keeps the curve rig's
    ``sigma_d``, so that ``d_min / sigma_d`` is the same for every ``corr_u``); ``noise``: an elliptical
    :class:`stereo_uq.geometry.noise.NoiseModel` (default Gaussian; ``sigma_px`` is its scale, ``d / sigma_d`` the
    scale's, and the propagators get its covariance); ``stream``: the name the samples' seed is drawn
    from (:func:`stereo_uq.groundtruth.seeding.scenario_seed`).

    ``calibration``, ``yaw_ratio``: rig-parameter sigmas, and a yaw sigma given as ``f sigma_psi / sigma_d``, that
    the Monte Carlo draws for every sample (Gaussian pixel noise only; the
    Hellinger distance is then the ensemble's, :mod:`stereo_uq.groundtruth.ensemble`, on its first
    :data:`~stereo_uq.groundtruth.ensemble.ENSEMBLE_HELLINGER_SAMPLES` samples); ``input_dims``: the dimensions
    ``n`` of the augmented input the methods propagate (default ``4 +`` the active parameters), each made up by
    inert parameters (:func:`inert_added`): the sigma-point methods depend on ``n``, the others do not and are
    measured once. The table's ``input_dim`` and ``yaw_ratio`` (``f sigma_psi / sigma_d``) columns say which."""
    methods = list(methods or METHODS)
    noise = GAUSSIAN if noise is None else noise
    if not noise.elliptical:
        raise ValueError(f"the curves need the exact density: {noise.describe()} has none")
    if not v_scale > 0:
        raise ValueError(f"v_scale must be > 0, got {v_scale}")
    if sigma_px is None:  # the curve rig's sigma_d at every corr_u
        sigma_px = CURVE_RIG["sigma_px"] * sigma_disparity_px(1.0) / sigma_disparity_px(1.0, corr_u)
    s_u = float(sigma_px)
    scene = sweep_scene(CURVE_RIG["focal_px"], CURVE_RIG["baseline_m"], s_u, ratios, corr_u)
    (rows, model), = rig_groups(scene)
    pids = scene["point_id"].to_numpy()
    mu = scene[["uL_px", "vL_px", "uR_px", "vR_px"]].to_numpy(dtype=float)
    cov = np.ascontiguousarray(pixel_covariance(np.full(len(mu), s_u), corr_u, corr_v))
    cov[:, [1, 3], :] *= v_scale
    cov[:, :, [1, 3]] *= v_scale
    cov_prop = cov if noise.is_gaussian else noise.propagation_covariance(cov)[0]
    sd = float(scene["sigma_disparity_px"].iloc[0])
    phys = CalibrationSigmas.from_mapping(calibration)
    if yaw_ratio:
        phys = CalibrationSigmas.from_mapping({**phys.as_dict(),
                                               "sigma_yaw_deg": float(np.degrees(yaw_ratio * sd / CURVE_RIG["focal_px"]))})
    if phys.any and not noise.is_gaussian:
        raise ValueError(f"calibration uncertainty is drawn with Gaussian pixel noise only, not {noise.describe()}")
    dims = [int(n) for n in (input_dims or [4 + len(phys.active)])]
    gauss = _gaussians(model, mu, cov_prop, pids, phys, dims, methods)
    g = gauss.for_diagnostics()
    model_mc, mu_mc, cov_mc = calibrated(model, mu, cov, phys)
    plan = blocks.iter_blocks(mu_mc, cov_mc, samples, scenario_seed(seed, stream), min(block_size, samples),
                              point_ids=pids, noise=noise)
    exact = RigEnsemble(model.rectified, phys) if phys.any else model.rectified
    h_blocks = -(-ENSEMBLE_HELLINGER_SAMPLES // min(block_size, samples)) if phys.any else None
    d = sample_diagnostics(model_mc.conditioned(d_min_px), plan, g, level=0.95, exact=exact, d_min_px=d_min_px,
                           levels=levels, hellinger_blocks=h_blocks)
    yaw_ratio = float(np.radians(phys.sigma_yaw_deg) * CURVE_RIG["focal_px"] / sd) if phys.sigma_yaw_deg > 1e-6 else 0.0
    parts = []
    for k in gauss.keys:
        v = gauss.valid[k]
        df = pd.DataFrame({"method": k[0], "variant": k[1], "d_over_sigma_d": scene["d_over_sigma_d"].to_numpy(),
                           "method_valid": v, "samples": d["n"], "input_dim": k[2], "yaw_ratio": yaw_ratio})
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
        cols = [c for c in ("noise_model", "corr_u", "yaw_ratio", "input_dim") if c in curves]
        keys = curves[cols].drop_duplicates()
        if len(keys) != 1:
            raise ValueError(f"threshold_shifts compares single curve sets, got {len(keys)}")
        r = keys.iloc[0]
        return {"noise_model": r["noise_model"], "corr_u": float(r["corr_u"]),
                "yaw_ratio": float(r.get("yaw_ratio", 0.0)), "input_dim": int(r.get("input_dim", 4))}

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
    for quantity, value, sigmas, q, n in _calibration_bounds():
        try:  # the calibrated curves this run holds at (q, n); without them the lookup has none to bound either
            ref_cal = curves_at(curves, 0.0, "gaussian", q, n)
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


def _calibration_bounds():
    """The invariance table's calibrated rows: ``(quantity, value, sigmas, yaw_ratio, input_dim)`` of sigma_cx at
    its bound alone, and of every parameter of :data:`stereo_uq.trust.curves.CALIBRATION_BOUNDS` at its bound at once
    with a yaw ratio of 0.5, each against the calibrated curves of the same yaw ratio and input dimension."""
    f, b, sd = CURVE_RIG["focal_px"], CURVE_RIG["baseline_m"], sigma_disparity_px(CURVE_RIG["sigma_px"])
    B = CALIBRATION_BOUNDS
    every = {"sigma_focal_px": B["sigma_f/f"] * f, "sigma_baseline_m": B["sigma_b/b"] * b,
             "sigma_cx_px": B["sigma_cx/sigma_d"] * sd, "sigma_cy_px": B["sigma_cy/sigma_d"] * sd,
             "sigma_pitch_deg": float(np.degrees(B["f sigma_pitch/sigma_d"] * sd / f))}
    return (("sigma_cx/sigma_d", B["sigma_cx/sigma_d"], {"sigma_cx_px": every["sigma_cx_px"]}, 0.0, 5),
            ("calibration bounds, f sigma_yaw/sigma_d", 0.5, every, 0.5, 10))
