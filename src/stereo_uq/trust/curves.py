"""The trust criteria against d / sigma_d, measured once, shipped with the library, and looked up.

Layer: pipeline. For a rectified rig the chapter's two trust criteria (the coverage of a method's
ellipsoid and the Hellinger distance between the exact distribution and the method's Gaussian) depend on
the rig, the point and the pixel noise through ``d / sigma_d``, the uL-uR correlation ``corr_u`` and the
noise model, which the shipped table is keyed by; every other quantity is exactly irrelevant or bounded,
and the table ``regime_invariance`` (:func:`invariance_table`) measures each one's effect against the
Monte Carlo floor. Write ``x = (uL, vL, uR, vR)``, ``v_bar = (vL + vR) / 2``, ``d = uL - uR`` and
``u' = uL - d / 2``; then ``(X, Y, Z) = ((u' - cx) b / d + b / 2, (v_bar - cy) b / d, f b / d)``.

- **Lateral and vertical offsets.** Moving the point so that its mean pixels shift by ``a`` in ``uL``
  and ``uR`` (``c`` in ``v``) at the same ``d`` maps every output to ``(X + (a / f) Z, Y + (c / f) Z, Z)``:
  a linear shear ``y -> A y`` of the output, the same for every sample. The input covariance is
  unchanged, so every propagator's sigma points (or Jacobian) move with the mean and each method's
  Gaussian is mapped by the same ``A`` (``UT(A f) = A UT(f)``: the methods are linear in ``f``). The
  ellipsoid membership ``(y - m)^T C^-1 (y - m)`` and the Hellinger distance are invariant under a common
  invertible affine map of both distributions. Hence coverage and Hellinger are the same (tested to
  rounding).
- **The baseline and the focal length at fixed d.** ``b -> s b`` scales the output (``A = s I``); ``f``
  enters only through ``d`` and the shear above.
- **The vL-vR correlation and anisotropic noise (sigma_v != sigma_u).** With the v noise independent of
  the u noise, ``f`` depends on the v noise only through ``v_bar``, and linearly given ``d``:
  ``Y = (mu_v - cy) b / d + (v_bar - mu_v) b / d``. Changing ``var(v_bar)`` by ``s^2`` (through
  ``sigma_v`` or ``corr_v``) therefore maps the exact output by ``Y -> s Y + (1 - s) ((mu_v - cy) / f) Z``,
  a linear map the same for every sample (exactly so sample by sample when only ``sigma_v`` changes).
  The methods map the same way: linearisation and second order depend on the input covariance only
  through ``J Sigma J^T`` and ``tr(H Sigma H Sigma)``, in which only ``var(v_bar)`` appears; the Cholesky
  factor of the interleaved, u-v independent covariance is u-v block diagonal, so a sigma point (or a
  Gauss-Hermite node's v part) moves ``v_bar`` alone at the mean ``d``, where ``f`` is linear in it,
  and contributes ``f(mu)`` to the mean and ``var(v_bar) (b / d)^2`` to ``C_YY`` only. Both criteria are
  unchanged (tested: to rounding for ``sigma_v``, within Monte Carlo error for ``corr_v``).
- **The uL-uR correlation.** ``u'`` is independent of ``d`` for any ``corr_u``
  (``cov(uL - d / 2, d) = 0`` with equal variances), and ``X - b / 2`` is linear in ``u'`` given ``d``: at
  fixed ``d / sigma_d``, ``corr_u`` changes only ``var(u')``, an output map as above, for the truth,
  linearisation, second order and the inverse-depth Gaussian. The sigma-point methods (UT, cubature,
  Gauss-Hermite) are not invariant: the Cholesky columns of the u block move ``d`` by
  ``sigma_d sqrt((1 -+ corr_u) / 2)``, unequal steps in the non-linear direction. So ``corr_u`` is a key
  of the table, measured on a grid at the curve rig's ``sigma_d`` (so that ``d_min / sigma_d`` stays the
  same), and looked up by linear interpolation in ``corr_u`` between grid values.
- **The estimand's d_min / sigma_d.** The methods ignore it; it removes the mass
  ``eps = Phi(d_min / sigma_d - d / sigma_d)`` of the truth, which moves a coverage by at most
  ``eps / (1 - eps)`` and a Hellinger distance by at most ``sqrt(1 - sqrt(1 - eps))``; the lookup
  accepts ``d_min / sigma_d <= 1`` and the invariance table measures the thresholds' shift there.
- **The noise model.** Each elliptical model configured (``regime_curves.noise_models``) has curves of
  its own (``d / sigma_d`` by the model's scale), keyed by :attr:`stereo_uq.geometry.noise.NoiseModel.key`.

So a few curves per method and criterion answer every rectified rig: the shipped table
``data/regime_curves.parquet`` (made by the rules ``regime_curves_part`` and ``regime_curves`` and copied
there by the rule ``ship_regime_curves``; its provenance is in the file's metadata), from which
:func:`lookup_thresholds` gives, for any limits and any of the tabulated ellipsoid levels, the
threshold ``k`` of each method: the method is trusted while ``Z <= f b / (k sigma_d)``.
"""
from __future__ import annotations

import functools
from pathlib import Path

import numpy as np
import pandas as pd

from stereo_uq.evaluation.thresholds import TRUST_CRITERIA, level_column, trust_thresholds
from stereo_uq.pipeline import store as io

__all__ = ["shipped_curves", "lookup_thresholds", "SHIPPED", "curve_rig", "curves_at", "corr_u_range",
           "shipped_settings_match", "CURVE_SETTINGS_IGNORED"]

#: Keys of the config's ``regime_curves`` that do not change the curves themselves.
CURVE_SETTINGS_IGNORED = ("reuse_shipped",)

#: The shipped table.
SHIPPED = Path(__file__).resolve().parent / "data" / "regime_curves.parquet"


#: The rig and noise the curves are measured on (any rectified rig gives the same curves in d / sigma_d).
CURVE_RIG = dict(focal_px=718.856, baseline_m=0.5372, sigma_px=0.5)


def curve_rig() -> dict:
    return dict(CURVE_RIG)


def shipped_curves() -> tuple[pd.DataFrame, dict]:
    """The curves shipped with the library and their provenance (read once per process; a copy each call)."""
    df, prov = _read_shipped()
    return df.copy(), dict(prov)


@functools.lru_cache(maxsize=1)
def _read_shipped():
    return io.read_table(SHIPPED, "regime_curves")


def shipped_settings_match(curves: dict, seed: int, d_min_px: float) -> bool:
    """Whether the shipped curves were computed with exactly these settings (the config's ``regime_curves``
    with its defaults, the seed and the estimand): then the workflow reuses them instead of recomputing the
    same numbers (the curves are a deterministic function of the settings)."""
    import json

    want = {k: v for k, v in dict(curves, seed=seed, d_min_px=d_min_px).items() if k not in CURVE_SETTINGS_IGNORED}
    have = _read_shipped()[1].get("curves", {})
    have = {k: v for k, v in have.items() if k not in CURVE_SETTINGS_IGNORED}
    norm = lambda d: json.dumps(json.loads(json.dumps(d, default=float)), sort_keys=True)  # noqa: E731
    return norm(want) == norm(have)


def corr_u_range(curves: pd.DataFrame, noise_model: str = "gaussian") -> tuple[float, float]:
    """The ``corr_u`` range the curves of ``noise_model`` are tabulated over."""
    c = curves.loc[curves["noise_model"] == noise_model, "corr_u"]
    return (float(c.min()), float(c.max())) if len(c) else (np.nan, np.nan)


def curves_at(curves: pd.DataFrame, corr_u: float = 0.0, noise_model: str = "gaussian") -> pd.DataFrame:
    """The curves of one noise model at one ``corr_u``: a tabulated one, or linear interpolation between the
    two neighbouring tabulated values (every column of coverage, Hellinger and their standard errors; the
    grids share their ``d / sigma_d``). Outside the tabulated range, an error saying the range."""
    g = curves[curves["noise_model"] == noise_model]
    if g.empty:
        raise ValueError(f"the curves hold no noise model {noise_model!r}; they hold "
                         f"{sorted(set(curves['noise_model']))}")
    grid = np.unique(g["corr_u"].to_numpy(dtype=float))
    if not grid[0] - 1e-12 <= corr_u <= grid[-1] + 1e-12:
        raise ValueError(f"corr_u = {corr_u:g} is outside the curves' range [{grid[0]:g}, {grid[-1]:g}] for "
                         f"{noise_model}")
    j = int(np.clip(np.searchsorted(grid, corr_u), 1, max(grid.size - 1, 1)))
    order = ["method", "variant", "d_over_sigma_d"]
    if grid.size == 1 or np.isclose(corr_u, grid[j - 1]) or np.isclose(corr_u, grid[min(j, grid.size - 1)]):
        near = grid[np.argmin(np.abs(grid - corr_u))]
        return g[g["corr_u"] == near].sort_values(order, kind="stable").reset_index(drop=True)
    lo, hi = (g[g["corr_u"] == grid[k]].sort_values(order, kind="stable").reset_index(drop=True) for k in (j - 1, j))
    if not (lo[["method", "variant", "d_over_sigma_d"]].equals(hi[["method", "variant", "d_over_sigma_d"]])):
        raise ValueError("the curves of neighbouring corr_u do not share their d/sigma_d grid")
    w = (corr_u - grid[j - 1]) / (grid[j] - grid[j - 1])
    out = lo.copy()
    for c in [c for c in lo.columns if c.startswith(("coverage_", "hellinger_exact"))]:
        out[c] = (1 - w) * lo[c] + w * hi[c]
    out["method_valid"] = lo["method_valid"] & hi["method_valid"]
    out["corr_u"] = float(corr_u)
    return out


def lookup_thresholds(curves: pd.DataFrame, coverage_min: float, hellinger_max: float,
                      level: float = 0.95, corr_u: float = 0.0, noise_model: str = "gaussian") -> pd.DataFrame:
    """Per method, the threshold ``k`` in ``d / sigma_d`` of each trust criterion and the verdict, with
    intervals (:func:`stereo_uq.evaluation.thresholds.trust_thresholds` on the curves of ``noise_model`` at ``corr_u``,
    :func:`curves_at`, for these limits)."""
    curves = curves_at(curves, corr_u, noise_model)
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
