"""In-memory sweeps over d / sigma_d: the pipeline's own stages on on-axis points of one rig.

Layer: pipeline. Called by a rule script (``estimand_sensitivity``), by ``advise`` and by
:func:`stereo_uq.triangulate_with_uncertainty`; everything runs through
:mod:`stereo_uq.pipeline.stages` (scene, Monte Carlo on the declared estimand, propagation, metrics),
so a sweep's verdict uses exactly the chapter's criteria.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.evaluation.thresholds import regime_table
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, check_d_min, depth_at_ratio, sigma_disparity_px
from stereo_uq.geometry.noise import GAUSSIAN
from stereo_uq.groundtruth.ensemble import ENSEMBLE_HELLINGER_SAMPLES
from stereo_uq.groundtruth.settings import MonteCarloSettings
from stereo_uq.pipeline.scenes import build_scene
from stereo_uq.pipeline.stages import mc_merge, mc_shard, propagate_scene, scene_metrics
from stereo_uq.propagation.registry import METHODS

__all__ = ["sweep", "sweep_scene", "sweep_ratios", "estimand_sensitivity", "SWEEP_BLOCK", "SWEEP_GROUPS", "ESTIMAND_MARGIN"]

#: Block size and jackknife groups of a sweep's Monte Carlo.
SWEEP_BLOCK = 8192
SWEEP_GROUPS = 8
#: A sweep's least ``d / sigma_d`` lies this many sigma_d above the estimand's ``d_min / sigma_d``: there the
#: conditioning ``d > d_min`` removes at most 2.3 % of the mass, so every point keeps its samples.
ESTIMAND_MARGIN = 2.0


def sweep_ratios(ratio_range, n_ratios: int, sigma_d: float, d_min_px: float = DEFAULT_D_MIN_PX) -> np.ndarray:
    """The ``d / sigma_d`` a sweep measures: ``n_ratios`` from ``ratio_range[0]`` down to ``ratio_range[1]``,
    geometric, and no lower than ``d_min / sigma_d +`` :data:`ESTIMAND_MARGIN`.

    Below that the estimand ``d > d_min`` removes most of a point's samples (all of them, at sub-pixel sigmas:
    at 0.02 px and d_min 0.25 px, d_min / sigma_d = 8.8), and no Gaussian is judged there. Where the floor
    reaches the top of the range the range moves up with it (five times the floor): the methods are then
    judged where the estimand keeps the points. Unchanged wherever ``d_min / sigma_d <= 1`` (the curves' domain).

    Parameters
    ----------
    ratio_range : tuple of float
        ``(high, low)`` ``d / sigma_d``, dimensionless.
    n_ratios : int
        How many.
    sigma_d : float
        The disparity's standard deviation, px.
    d_min_px : float
        The estimand's least disparity, px.

    Returns
    -------
    ndarray
        The ratios, from high to low (dimensionless).
    """
    hi, lo = float(ratio_range[0]), float(ratio_range[1])
    floor = d_min_px / sigma_d + ESTIMAND_MARGIN
    if floor > lo:
        lo = floor
        hi = max(hi, 5.0 * floor)
    return np.geomspace(hi, lo, n_ratios)


def sweep_scene(focal_px: float, baseline_m: float, sigma_px: float, ratios, corr_u: float = 0.0,
                lateral_m: float = 0.0, height_m: float = 0.0, axis_offset: float = 0.0) -> pd.DataFrame:
    """A scene of points at the given ``d / sigma_d`` (on the optical axis unless offset) on a rig wide
    enough for every one of them; ``axis_offset``: every point at the normalised image coordinate ``X / Z = a``
    (dimensionless), shifted by ``lateral_m`` (``lateral_m = baseline_m`` puts it at ``a`` in the right image)."""
    sd = sigma_disparity_px(sigma_px, corr_u)
    depths = depth_at_ratio(focal_px, baseline_m, np.asarray(ratios, dtype=float), sd)
    a = float(axis_offset)
    half = float(np.ceil(focal_px * baseline_m / depths.min())) + 10.0 + focal_px * max(
        abs(lateral_m) / depths.min(), abs(a))
    tall = 50.0 + focal_px * abs(height_m) / depths.min()
    config = {
        "rig": {"focal_px": focal_px, "baseline_m": baseline_m, "cx": half, "cy": tall,
                "image_width_px": int(2 * half) + 1, "image_height_px": int(2 * tall) + 1},
        "noise": {"sigma_px": sigma_px, "corr_u": corr_u, "corr_v": 0.0},
        "defaults": {"depth_m": float(depths[0]), "lateral_m": lateral_m, "height_m": height_m},
        "scenarios": {"advise": {"sweep": "depth_m", "values": [float(z) for z in depths]}},
    }
    if not a:
        return build_scene("advise", config)
    parts = []  # one point per depth, each at X = a Z (+ lateral_m), on the same rig
    for z in depths:
        config["defaults"] = {"depth_m": float(z), "lateral_m": lateral_m + a * float(z), "height_m": height_m}
        config["scenarios"]["advise"]["values"] = [float(z)]
        parts.append(build_scene("advise", config))
    out = pd.concat(parts, ignore_index=True)
    out["point_id"] = np.arange(len(out))
    return out


def sweep(focal_px: float, baseline_m: float, sigma_px: float, ratios, corr_u: float = 0.0, methods=None,
          samples: int = 200_000, seed: int = 1, level: float = 0.95, d_min_px: float = DEFAULT_D_MIN_PX,
          unstable_rel_se: float = 0.1, calibration=None, noise=None, axis_offset: float = 0.0,
          hellinger_samples: int | None = None) -> pd.DataFrame:
    """The metrics table (:func:`stereo_uq.pipeline.stages.scene_metrics`) of on-axis points at the given d / sigma_d;
    with ``calibration`` sigmas (:class:`stereo_uq.propagation.calibrated.CalibrationSigmas`) the Monte Carlo draws a
    rig for every sample and the methods propagate the augmented input; ``noise`` is the pixel noise model
    (:class:`~stereo_uq.geometry.noise.NoiseModel`, default Gaussian; ``sigma_px`` is its scale); ``axis_offset``:
    the points at ``a = (u_R - c_x) / f`` in the right image instead of on the axis (an off-axis check; where the yaw
    and the focal length's lateral error are keyed, :mod:`stereo_uq.trust.curve_keys`); ``hellinger_samples``: with
    calibration, the samples a point's Hellinger distance is judged on (default
    :data:`~stereo_uq.groundtruth.ensemble.ENSEMBLE_HELLINGER_SAMPLES`; ``advise --verify`` takes all)."""
    methods = list(methods or METHODS)
    scene = sweep_scene(focal_px, baseline_m, sigma_px, ratios, corr_u, lateral_m=baseline_m if axis_offset else 0.0,
                        axis_offset=axis_offset)
    settings = MonteCarloSettings(seed, samples, SWEEP_BLOCK, SWEEP_GROUPS, d_min_px, calibration=calibration,
                                  noise=GAUSSIAN if noise is None else noise,
                                  ensemble_hellinger_samples=ENSEMBLE_HELLINGER_SAMPLES if hellinger_samples is None
                                  else hellinger_samples)
    mc_df, groups_df = mc_merge([mc_shard(scene, settings, 1, 0)], scene, settings, unstable_rel_se)
    # a method undefined at far sweep points is expected: the table flags it (failure), no log line per point
    prop = [propagate_scene(scene, m, {}, noise=settings.noise, calibration=settings.calibration, warn=False)
            for m in methods]
    # the quadrature reference is not part of the verdict: skipped here
    return scene_metrics(scene, mc_df, groups_df, prop, settings, samples, level, reference=False)


def estimand_sensitivity(d_min_values, samples: int, seed: int, limits: dict, methods, level: float,
                         focal_px: float, baseline_m: float, sigma_px: float, corr_u: float = 0.0,
                         n_ratios: int = 24, ratio_range=(60.0, 3.0)) -> pd.DataFrame:
    """Trust thresholds (every criterion and the verdict) of the same on-axis sweep for each ``d_min``.

    One table: the rows of :func:`stereo_uq.evaluation.thresholds.regime_table` with a ``d_min_px`` column and
    ``removed_fraction_max``, the largest fraction of samples the conditioning removed on the sweep.
    The sweep's seed is the same for every ``d_min`` (common random numbers), so the differences
    between rows are those of the estimand, not of the draws.
    """
    rows = []
    for d_min in d_min_values:
        m = sweep(focal_px, baseline_m, sigma_px, np.geomspace(*ratio_range, n_ratios), corr_u, methods, samples,
                  seed, level, check_d_min(d_min, "estimand.sensitivity_d_min_px"))
        t = regime_table(m, limits, focal_px, baseline_m, sigma_px, corr_u)
        t.insert(0, "d_min_px", float(d_min))
        t["removed_fraction_max"] = float(m["rejected_fraction"].max())
        rows.append(t)
    return pd.concat(rows, ignore_index=True)
