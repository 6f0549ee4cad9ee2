"""The curve study: measuring the trust curves (coverage at each tabulated level and the exact Hellinger
distance against d / sigma_d, :func:`measure_curves`) and bounding what the lookup ignores
(:func:`invariance_table`); :mod:`stereo_uq.trust.curves` looks the shipped ones up."""
from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.evaluation.diagnostics import coverage_se, sample_diagnostics
from stereo_uq.evaluation.thresholds import CROSSED, CURVE_LEVELS, TRUST_CRITERIA, level_column
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, sigma_disparity_px
from stereo_uq.geometry.noise import GAUSSIAN, pixel_covariance
from stereo_uq.groundtruth import blocks
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.pipeline.metrics_stage import Gaussians
from stereo_uq.pipeline.scenes import rig_groups
from stereo_uq.propagation.methods import method_call, propagate_points
from stereo_uq.propagation.registry import METHODS
from stereo_uq.trust.curves import CURVE_RIG, curves_at, lookup_thresholds
from stereo_uq.trust.sweeps import sweep_scene

__all__ = ["measure_curves", "threshold_shifts", "invariance_table", "INVARIANCE_LIMITS"]

def measure_curves(ratios, samples: int, seed: int, methods=None, levels=CURVE_LEVELS,
                   d_min_px: float = DEFAULT_D_MIN_PX, block_size: int = 65536, corr_u: float = 0.0,
                   corr_v: float = 0.0, v_scale: float = 1.0, sigma_px: float | None = None, noise=None,
                   stream: str = "regime_curves") -> pd.DataFrame:
    """Coverage at every level and the exact Hellinger distance, with standard errors, of each method on
    on-axis points at the given ``d / sigma_d`` (table ``regime_curves``).

    ``corr_u``, ``corr_v``: the uL-uR and vL-vR noise correlations; ``v_scale``: sigma_v / sigma_u
    (anisotropic pixel noise); ``sigma_px``: sigma_u (default: the one that keeps the curve rig's
    ``sigma_d``, so that ``d_min / sigma_d`` is the same for every ``corr_u``); ``noise``: an elliptical
    :class:`stereo_uq.geometry.noise.NoiseModel` (default Gaussian; ``sigma_px`` is its scale, ``d / sigma_d`` the
    scale's, and the propagators get its covariance); ``stream``: the name the samples' seed is drawn
    from (:func:`stereo_uq.groundtruth.seeding.scenario_seed`)."""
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
    gauss = Gaussians({}, {}, {}, {})
    for m in sorted(methods):  # the order of Gaussians.from_tables
        fn, func, kw, rep = method_call(model, m)
        mean_y, cov_y, _, failure = propagate_points(fn, func, mu, cov_prop, kw, pids, m, repeats=0, warn=False)
        key = (m, "default")
        gauss.mean[key], gauss.cov[key], gauss.valid[key], gauss.representation[key] = mean_y, cov_y, failure == "", rep
    g = gauss.for_diagnostics()
    plan = blocks.iter_blocks(mu, cov, samples, scenario_seed(seed, stream), min(block_size, samples),
                              point_ids=pids, noise=noise)
    d = sample_diagnostics(model.conditioned(d_min_px), plan, g, level=0.95, exact=model.rectified,
                           d_min_px=d_min_px, levels=levels)
    parts = []
    for k in gauss.keys:
        v = gauss.valid[k]
        df = pd.DataFrame({"method": k[0], "variant": k[1], "d_over_sigma_d": scene["d_over_sigma_d"].to_numpy(),
                           "method_valid": v, "samples": d["n"]})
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
        keys = curves[["noise_model", "corr_u"]].drop_duplicates()
        if len(keys) != 1:
            raise ValueError(f"threshold_shifts compares single curve sets, got {len(keys)}")
        return {"noise_model": keys["noise_model"].iloc[0], "corr_u": float(keys["corr_u"].iloc[0])}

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
    - ``corr_u`` and each noise model: tabulated (from ``curves`` itself).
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
    return pd.concat(out, ignore_index=True)
