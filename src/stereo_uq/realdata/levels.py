"""Reliability at every level, held out and across scenes, with block-bootstrap standard errors; and the
sparsification curves of the matchers' confidences.

Layer: pipeline (of the real data). Called by the rule ``realdata_levels``. Each scene's matches (one matcher, one
scale, :func:`~stereo_uq.realdata.matchers.matcher_table`) are split by a checkerboard of ``block_px`` squares
(:func:`split_three`): the squares with an even index sum are the fit half, the others held out; the fit half's
squares with an even column index train the scale model, the others calibrate it. Models (:data:`LEVEL_MODELS`),
each an interval ``d +- h`` in disparity mapped to depth (:func:`~stereo_uq.realdata.conformal.depth_bounds`):

- ``robust``: ``h = z_c sigma``, ``sigma = 1.4826 MAD`` of the fit half (a Gaussian of the core);
- ``screened``: the recipe ``noise`` recommends (:func:`~stereo_uq.realdata.screening.fitted_choices`: fitted at
  ``recipe_level``; matches within its screening distance of an edge get no interval), used as a Gaussian sigma
  at every level, as ``advise --sigma-from`` and a Kalman filter use it;
- ``per_match``: split conformal on the per-match scale (:mod:`~stereo_uq.realdata.conformal`), every match;
- ``per_match_trusted``: the same, near-edge matches flagged as not trusted (no interval);
- ``per_match_confident``: the same, only the most confident matches (smallest scale), as many as ``screened``
  keeps of the same test set: the widths of the two at one kept fraction;
- ``per_match_default``: the per-match model on the evidence any user has (their map's edges and their left
  image's texture: :data:`~stereo_uq.realdata.conformal.FEATURES` ``["map"]``), every match.

Rows with ``scene_fit`` = :data:`POOLED` are the shipped default of each matcher family: ``per_match_default``
fitted on the fit halves of every scene together, tested on each scene's held-out half; its cross-scene rows
(fitted on one scene, tested on another) say how it transfers.

``coverage_se`` is a spatial block bootstrap (:func:`~stereo_uq.realdata.bootstrap.block_bootstrap_se`): squares
of ``bootstrap_block_px`` or of the misses' correlation length where that is longer (columns
``bootstrap_block_px``, ``correlation_length_px``).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.realdata.bootstrap import block_bootstrap_se, correlation_length_px
from stereo_uq.realdata.conformal import FEATURES, depth_bounds, fit_per_match
from stereo_uq.realdata.errors import robust_sigma
from stereo_uq.realdata.screening import checkerboard_fit_half, fitted_choices

__all__ = ["LEVEL_MODELS", "LEVELS", "POOLED", "split_three", "fit_models", "pooled_models", "intervals",
           "levels_table", "interval_row", "sparsification_table", "sparsification_curve", "tables_of"]

LEVEL_MODELS = ("robust", "screened", "per_match", "per_match_trusted", "per_match_confident", "per_match_default")
#: The models of the pooled default (no single-scene recipe to pool).
POOLED_MODELS = ("per_match_default",)
#: The nominal levels of table ``realdata_levels``.
LEVELS = (0.5, 0.68, 0.8, 0.9, 0.95, 0.99)
#: ``scene_fit`` of the default model, fitted on every scene.
POOLED = "both"


def split_three(matches: pd.DataFrame, block_px: int):
    """``(train, calibration, held)``: the fit half's two parts and the held-out half (see the module)."""
    b = int(block_px)
    fit = checkerboard_fit_half(matches["x_px"], matches["y_px"], b)
    train = fit & ((np.floor(matches["x_px"].to_numpy(float)).astype(np.int64) // b) % 2 == 0)
    parts = matches[train], matches[fit & ~train], matches[~fit]
    if min(len(p) for p in parts) < 50:
        raise ValueError(f"too few matches in a part of the {b} px checkerboard ({', '.join(str(len(p)) for p in parts)})")
    return parts


def _rig(matches: pd.DataFrame) -> dict:
    return {k: float(matches[k].iloc[0]) for k in ("doffs_px", "focal_px", "baseline_m")}


def fit_models(matches: pd.DataFrame, family: str, block_px: int, recipe_level: float, distances, keep_min: float,
               near_edge_px: float, bins: int = 5) -> dict:
    """Every model of :data:`LEVEL_MODELS` fitted on the fit half of one scene's matches: name -> parameters."""
    train, cal, _ = split_three(matches, block_px)
    fit = pd.concat([train, cal])
    screened, dist = fitted_choices(fit, _rig(fit), recipe_level, distances, keep_min)["screened"]
    pm = fit_per_match(train, cal, family, near_edge_px, bins)
    default = fit_per_match(train, cal, family, near_edge_px, bins, FEATURES["map"])
    return {"robust": robust_sigma(fit["error_px"]), "screened": (float(screened), float(dist)), "per_match": pm,
            "per_match_default": default}


def pooled_models(tables: dict, block_px: int, near_edge_px: float, bins: int = 5) -> dict:
    """Per matcher family, the default per-match model (evidence :data:`~stereo_uq.realdata.conformal.FEATURES`
    ``["map"]``) fitted on the fit halves of every scene of ``tables`` together."""
    out = {}
    for family in sorted({m for _, m in tables}):
        parts = [split_three(t, block_px) for (s, m), t in sorted(tables.items()) if m == family]
        out[family] = {"per_match_default": fit_per_match(pd.concat([p[0] for p in parts]),
                                                          pd.concat([p[1] for p in parts]), family, near_edge_px, bins,
                                                          FEATURES["map"])}
    return out


def intervals(models: dict, model: str, test: pd.DataFrame, level: float):
    """``(kept, half_px)``: which test matches ``model`` gives an interval at ``level``, and its half width (px)."""
    from scipy.special import ndtri  # here, not at import: advise's lookups import this module and never call it

    z = float(ndtri(0.5 + level / 2))
    if model == "robust":
        return np.ones(len(test), bool), np.full(len(test), z * models["robust"])
    if model == "screened":
        sigma, dist = models["screened"]
        return test["edge_distance_px"].to_numpy(float) >= dist, np.full(len(test), z * sigma)
    if model == "per_match_default":
        return np.ones(len(test), bool), models["per_match_default"].half_width_px(test, level)
    pm = models["per_match"]
    half = pm.half_width_px(test, level)
    if model == "per_match":
        return np.ones(len(test), bool), half
    if model == "per_match_trusted":
        return ~pm.near(test), half
    if model == "per_match_confident":
        share = intervals(models, "screened", test, level)[0].mean()
        scale = pm.scale(test)
        order = np.argsort(scale, kind="stable")[: int(round(share * len(test)))]
        kept = np.zeros(len(test), bool)
        kept[order] = True
        return kept, half
    raise ValueError(f"unknown model {model!r}; known: {LEVEL_MODELS}")


def _test_sets(tables: dict, block_px: int, pooled: bool):
    """(scene_fit, scene_test, matcher) -> test matches: the held-out half of the same scene, all of another; the
    pooled model on each scene's held-out half."""
    out = {}
    for (scene, matcher), m in sorted(tables.items()):
        for (other, matcher2), m2 in sorted(tables.items()):
            if matcher2 == matcher:
                out[(scene, other, matcher)] = split_three(m, block_px)[2] if other == scene else m2
        if pooled:
            out[(POOLED, scene, matcher)] = split_three(m, block_px)[2]
    return out


def interval_row(fitted: dict, model: str, test: pd.DataFrame, level: float, square: float, replicates: int,
                 rng) -> dict:
    """One model's intervals on ``test`` at ``level``: coverage, block-bootstrap s.e. (squares of ``square`` px),
    median width (m), median half width (px), kept share and number."""
    rig = _rig(test)
    kept, half = intervals(fitted, model, test, level)
    z = test["z_true_m"].to_numpy(float)[kept]
    lo, hi = depth_bounds(test["d_measured_px"].to_numpy(float)[kept], half[kept], rig["focal_px"], rig["baseline_m"],
                          rig["doffs_px"])
    hit = (lo <= z) & (z <= hi)
    return {"coverage": float(hit.mean()) if hit.size else float("nan"),
            "coverage_se": block_bootstrap_se(hit, test["x_px"][kept], test["y_px"][kept], square, replicates, rng),
            "median_width_m": float(np.median(hi - lo)) if hit.size else float("nan"),
            "median_half_width_px": float(np.median(half[kept])) if hit.size else float("nan"),
            "kept_fraction": float(kept.mean()), "matches": int(kept.sum())}


def levels_table(tables: dict, recipe: dict, settings: dict, seed: int):
    """Table ``realdata_levels``: for each (scene fitted, scene tested, matcher, model, level), the coverage of
    the true depth, its block-bootstrap s.e., the median width (m; and the median half width, px), the share of
    test matches given an interval and their number.

    Parameters
    ----------
    tables : dict
        (scene, matcher) -> matches (:func:`~stereo_uq.realdata.matchers.matcher_table` with ``doffs_px,
        focal_px, baseline_m`` columns of its scale).
    recipe : dict
        The screened recipe's ``level``, ``distances`` (px) and ``keep_min`` (config ``realdata``).
    settings : dict
        Config ``realdata.levels``: ``levels``, ``checkerboard_block_px`` (the split's square, px of the matched
        scale), ``near_edge_px``, ``scale_bins``, ``bootstrap_block_px``, ``bootstrap_replicates``, ``stride_px``.
    seed : int
        The root seed of the bootstrap.

    Returns
    -------
    (DataFrame, dict)
        The table and the fitted models per (scene, matcher) and per (:data:`POOLED`, matcher).
    """
    from scipy.special import ndtri

    levels, near_edge_px, bins = settings["levels"], settings["near_edge_px"], settings["scale_bins"]
    block_px = int(settings["checkerboard_block_px"])
    bootstrap_block_px, replicates, stride = (settings[k] for k in ("bootstrap_block_px", "bootstrap_replicates",
                                                                   "stride_px"))
    recipe_level, distances, keep_min = recipe["level"], recipe["distances"], recipe["keep_min"]
    models = {k: fit_models(m, k[1], block_px, recipe_level, distances, keep_min, near_edge_px, bins)
              for k, m in sorted(tables.items())}
    pooled = len({s for s, _ in tables}) > 1
    if pooled:
        models.update({(POOLED, f): v for f, v in pooled_models(tables, block_px, near_edge_px, bins).items()})
    rows = []
    for (fit_scene, test_scene, matcher), test in _test_sets(tables, block_px, pooled).items():
        fitted = models[(fit_scene, matcher)]
        own_robust = models[(test_scene, matcher)]["robust"]  # the misses whose correlation sets the square
        corr = correlation_length_px(np.abs(test["error_px"].to_numpy(float)) > float(ndtri(0.975)) * own_robust,
                                     test["x_px"], test["y_px"], stride)
        square = max(float(bootstrap_block_px), corr)
        rng = np.random.default_rng(scenario_seed(seed, f"levels-{fit_scene}-{test_scene}-{matcher}"))
        for model in POOLED_MODELS if fit_scene == POOLED else LEVEL_MODELS:
            for level in levels:
                rows.append({"scene_fit": fit_scene, "scene_test": test_scene, "matcher": matcher, "model": model,
                             "level": float(level), **interval_row(fitted, model, test, level, square, replicates, rng),
                             "held_out": fit_scene in (test_scene, POOLED), "bootstrap_block_px": square,
                             "correlation_length_px": corr})
    return pd.DataFrame(rows), models


def sparsification_curve(abs_error, uncertainty, fractions) -> np.ndarray:
    """The mean absolute error of the matches left after removing the ``fraction`` most uncertain (ties in
    input order), at each of ``fractions``."""
    a = np.asarray(abs_error, dtype=float)[np.argsort(-np.asarray(uncertainty, dtype=float), kind="stable")]
    n = a.size
    tail = np.cumsum(a[::-1])[::-1]  # tail[i] = sum of a[i:]
    cut = [min(int(round(f * n)), n - 1) for f in fractions]
    return np.array([tail[i] / (n - i) for i in cut])


def sparsification_table(tables: dict, models: dict, block_px: int, steps: int = 20) -> pd.DataFrame:
    """Table ``realdata_sparsification``: per scene and matcher, on the held-out half, the area under the
    sparsification curve of the mean |error| (removed fraction 0 to ``1 - 1/steps``) for two confidences (the
    per-match scale, the edge distance), against the optimum (removing by |error| itself) and random order (the
    mean, flat); ``ratio_to_optimal = auc / auc_optimal`` (Hu & Mordohai 2012; Poggi et al. 2021)."""
    fractions = np.arange(steps) / steps
    rows = []
    for (scene, matcher), m in sorted(tables.items()):
        held = split_three(m, block_px)[2]
        a = np.abs(held["error_px"].to_numpy(float))
        optimal = float(np.trapezoid(sparsification_curve(a, a, fractions), fractions))
        conf = {"per_match": models[(scene, matcher)]["per_match"].scale(held),
                "edge_distance": -held["edge_distance_px"].to_numpy(float)}
        for name, u in conf.items():
            auc = float(np.trapezoid(sparsification_curve(a, u, fractions), fractions))
            rows.append({"scene": scene, "matcher": matcher, "confidence": name, "auc_px": auc,
                         "auc_optimal_px": optimal, "auc_random_px": float(a.mean() * fractions[-1]),
                         "ratio_to_optimal": auc / optimal, "matches": int(a.size)})
    return pd.DataFrame(rows)


def tables_of(matches: pd.DataFrame) -> dict:
    """(scene, matcher) -> its rows of table ``realdata_levels_matches``, in the table's order."""
    return {k: g.reset_index(drop=True) for k, g in matches.groupby(["scene", "matcher"], sort=False)}
