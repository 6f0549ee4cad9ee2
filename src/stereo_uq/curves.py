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
  its own (``d / sigma_d`` by the model's scale), keyed by :attr:`stereo_uq.noise.NoiseModel.key`.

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

from .estimand import DEFAULT_D_MIN_PX
from .methods import METHODS
from .regime import CURVE_LEVELS, TRUST_CRITERIA, level_column, trust_thresholds

__all__ = ["CURVE_LEVELS", "measure_curves", "shipped_curves", "lookup_thresholds", "SHIPPED", "level_column",
           "curve_rig", "curve_sets", "curve_ratios", "curves_at", "corr_u_range", "threshold_shifts",
           "invariance_table", "INVARIANCE_LIMITS"]

#: The shipped table.
SHIPPED = Path(__file__).resolve().parent / "data" / "regime_curves.parquet"
#: The rig and noise the curves are measured on (any rectified rig gives the same curves in d / sigma_d).
CURVE_RIG = dict(focal_px=718.856, baseline_m=0.5372, sigma_px=0.5)


def curve_rig() -> dict:
    return dict(CURVE_RIG)


def measure_curves(ratios, samples: int, seed: int, methods=None, levels=CURVE_LEVELS,
                   d_min_px: float = DEFAULT_D_MIN_PX, block_size: int = 65536, corr_u: float = 0.0,
                   corr_v: float = 0.0, v_scale: float = 1.0, sigma_px: float | None = None, noise=None,
                   stream: str = "regime_curves") -> pd.DataFrame:
    """Coverage at every level and the exact Hellinger distance, with standard errors, of each method on
    on-axis points at the given ``d / sigma_d`` (table ``regime_curves``).

    ``corr_u``, ``corr_v``: the uL-uR and vL-vR noise correlations; ``v_scale``: sigma_v / sigma_u
    (anisotropic pixel noise); ``sigma_px``: sigma_u (default: the one that keeps the curve rig's
    ``sigma_d``, so that ``d_min / sigma_d`` is the same for every ``corr_u``); ``noise``: an elliptical
    :class:`stereo_uq.noise.NoiseModel` (default Gaussian; ``sigma_px`` is its scale, ``d / sigma_d`` the
    scale's, and the propagators get its covariance); ``stream``: the name the samples' seed is drawn
    from (:func:`stereo_uq.scenes.scenario_seed`)."""
    from . import blocks
    from .estimand import sigma_disparity_px
    from .noise import GAUSSIAN
    from .assess import Gaussians
    from .diagnostics import coverage_se, sample_diagnostics
    from .methods import method_call, propagate_points
    from .noise import pixel_covariance
    from .scenes import rig_groups, scenario_seed
    from .sweeps import sweep_scene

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


def shipped_curves() -> tuple[pd.DataFrame, dict]:
    """The curves shipped with the library and their provenance (read once per process; a copy each call)."""
    df, prov = _read_shipped()
    return df.copy(), dict(prov)


@functools.lru_cache(maxsize=1)
def _read_shipped():
    from . import io

    return io.read_table(SHIPPED, "regime_curves")


def curve_ratios(regime_curves: dict) -> np.ndarray:
    """The d/sigma_d of the curves (config ``regime_curves``): log-spaced over the range, and denser in each
    dense range, largest first."""
    r = [np.geomspace(regime_curves["ratio_max"], regime_curves["ratio_min"], regime_curves["points"])]
    r += [np.geomspace(hi, lo, regime_curves["dense_points"] + 2)[1:-1] for lo, hi in regime_curves["dense"]]
    return np.unique(np.concatenate(r))[::-1]


def curve_sets(regime_curves: dict) -> list[dict]:
    """The curve sets the rule ``regime_curves`` measures (config ``regime_curves``): Gaussian noise at every
    ``corr_u`` of the grid, and each configured elliptical noise model at ``corr_u = 0``; each a dict with
    ``noise`` (the model's config section), ``corr_u``, ``key`` (``noise_model`` key, ``corr_u``) and
    ``stream`` (the seed's name: the Gaussian uncorrelated set keeps the historical ``regime_curves``)."""
    from .noise import noise_model

    sets = []
    for c in regime_curves.get("corr_u", [0.0]):
        sets.append({"noise": {"model": "gaussian"}, "corr_u": float(c)})
    for spec in regime_curves.get("noise_models", []):
        sets.append({"noise": dict(spec), "corr_u": 0.0})
    keys = set()
    for st in sets:
        st["key"] = f"{noise_model(st['noise']).key}|corr_u={st['corr_u']:g}"
        if st["key"] in keys:
            raise ValueError(f"regime_curves: the curve set {st['key']} is listed twice")
        keys.add(st["key"])
        st["stream"] = "regime_curves" if st["key"] == "gaussian|corr_u=0" else f"regime_curves/{st['key']}"
    return sets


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
    intervals (:func:`stereo_uq.regime.trust_thresholds` on the curves of ``noise_model`` at ``corr_u``,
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
    from .regime import CROSSED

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
