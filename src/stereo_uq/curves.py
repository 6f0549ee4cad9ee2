"""The trust criteria against d / sigma_d, measured once, shipped with the library, and looked up.

Layer: pipeline. For a rectified rig with Gaussian pixel noise the chapter's two trust criteria
(the coverage of a method's ellipsoid and the Hellinger distance between the exact distribution and
the method's Gaussian) depend on the rig, the point and the noise only through ``d / sigma_d``, up to
what this module's tests and the table ``regime_invariance`` bound. What is exact:

- **lateral and vertical offsets.** Moving the point so that its mean pixels shift by ``a`` in ``uL``
  and ``uR`` (``b`` in ``v``) at the same ``d`` maps every output ``(X, Y, Z) = (uL - cx, v - cy, f b) / d
  * (b, b, 1)`` to ``(X + (a / f) Z, Y + (b / f) Z, Z)``: a linear shear ``y -> A y`` of the output,
  the same for every sample. The input covariance is unchanged, so every propagator's sigma points
  (or Jacobian) move with the mean and each method's Gaussian is mapped by the same ``A``
  (``UT(A f) = A UT(f)``: the methods are linear in ``f``). The ellipsoid membership
  ``(y - m)^T C^-1 (y - m)`` and the Hellinger distance are invariant under a common invertible map
  of both distributions. Hence coverage and Hellinger are the same (tested to rounding).
- **the baseline and the focal length at fixed d.** ``b -> s b`` scales the output (``A = s I``);
  ``f`` enters only through ``d`` and the shear above.

So one curve per method and criterion in ``d / sigma_d`` answers every rectified rig: the shipped
table ``data/regime_curves.parquet`` (made by the rule ``regime_curves`` and copied there by the rule
``ship_regime_curves``; its provenance is in the file's metadata), from which
:func:`lookup_thresholds` gives, for any limits and any of the tabulated ellipsoid levels, the
threshold ``k`` of each method: the method is trusted while ``Z <= f b / (k sigma_d)``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .estimand import DEFAULT_D_MIN_PX
from .methods import METHODS
from .regime import CURVE_LEVELS, TRUST_CRITERIA, level_column, trust_thresholds

__all__ = ["CURVE_LEVELS", "measure_curves", "shipped_curves", "lookup_thresholds", "SHIPPED", "level_column",
           "curve_rig"]

#: The shipped table.
SHIPPED = Path(__file__).resolve().parent / "data" / "regime_curves.parquet"
#: The rig and noise the curves are measured on (any rectified rig gives the same curves in d / sigma_d).
CURVE_RIG = dict(focal_px=718.856, baseline_m=0.5372, sigma_px=0.5)


def curve_rig() -> dict:
    return dict(CURVE_RIG)


def measure_curves(ratios, samples: int, seed: int, methods=None, levels=CURVE_LEVELS,
                   d_min_px: float = DEFAULT_D_MIN_PX, block_size: int = 65536) -> pd.DataFrame:
    """Coverage at every level and the exact Hellinger distance, with standard errors, of each method on
    on-axis points at the given ``d / sigma_d`` (table ``regime_curves``)."""
    from . import blocks
    from .assess import Gaussians
    from .diagnostics import coverage_se, sample_diagnostics
    from .pipeline import propagate_scene
    from .scenes import rig_groups, scenario_seed, scene_inputs
    from .sweeps import sweep_scene

    methods = list(methods or METHODS)
    scene = sweep_scene(CURVE_RIG["focal_px"], CURVE_RIG["baseline_m"], CURVE_RIG["sigma_px"], ratios)
    (rows, model), = rig_groups(scene)
    pids, mu, cov = scene_inputs(scene)
    gauss = Gaussians.from_tables([propagate_scene(scene, m, {}) for m in methods])
    g = gauss.for_diagnostics()
    plan = blocks.iter_blocks(mu, cov, samples, scenario_seed(seed, "regime_curves"), min(block_size, samples),
                              point_ids=pids)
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
    return out


def shipped_curves() -> tuple[pd.DataFrame, dict]:
    """The curves shipped with the library and their provenance."""
    from . import io

    return io.read_table(SHIPPED, "regime_curves")


def lookup_thresholds(curves: pd.DataFrame, coverage_min: float, hellinger_max: float,
                      level: float = 0.95) -> pd.DataFrame:
    """Per method, the threshold ``k`` in ``d / sigma_d`` of each trust criterion and the verdict, with
    intervals (:func:`stereo_uq.regime.trust_thresholds` on the curves, for these limits)."""
    col = level_column(level)
    if col not in curves.columns:
        have = sorted(float(c.split("_")[1]) / 1000 for c in curves.columns if c.startswith("coverage_")
                      and not c.endswith("_se"))
        raise ValueError(f"the shipped curves hold coverage at levels {have}, not {level}")
    if not 0 < coverage_min < 1:
        raise ValueError(f"coverage_min must lie in (0, 1), got {coverage_min}")
    if not 0 < hellinger_max < 1:
        raise ValueError(f"hellinger_max must lie in (0, 1), got {hellinger_max}")
    m = curves.assign(coverage=curves[col], coverage_se=curves[level_column(level, True)])
    return trust_thresholds(m, {"coverage": coverage_min, "hellinger": hellinger_max}, criteria=TRUST_CRITERIA)
