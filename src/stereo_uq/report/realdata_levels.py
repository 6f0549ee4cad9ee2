"""The real-data reliability at every level as a thesis reader sees it, and the chapter's paragraph on it.

Layer: reporting. Views for :func:`stereo_uq.report.tables.write_table_files` of the tables ``realdata_levels``
and ``realdata_sparsification`` (:mod:`stereo_uq.realdata.levels`), and :func:`levels_paragraph`, whose every
number comes from those tables.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.report.numfmt import number, value_se
from stereo_uq.report.realdata_tables import _span
from stereo_uq.report.tables import Column

__all__ = ["levels_view", "sparsification_view", "levels_paragraph", "MODEL_LABELS", "SCENE_LABELS",
           "MATCHER_LABELS", "SHOWN_LEVELS"]

MODEL_LABELS = {"robust": "robust Gaussian", "screened": "screened (95 %)", "per_match": "per-match",
                "per_match_trusted": "per-match, edges flagged", "per_match_confident": "per-match, top as screened",
                "per_match_default": "default (edges, texture)"}
SCENE_LABELS = {"skimage_motorcycle": "Motorcycle", "opencv_aloe": "Aloe", "both": "both"}
#: Short scene names of the LaTeX table.
SCENE_SHORT = {"skimage_motorcycle": "Moto", "opencv_aloe": "Aloe", "both": "both"}
MATCHER_LABELS = {"own": "own NCC", "sgbm": "OpenCV SGBM", "bm": "OpenCV BM"}
#: The levels the LaTeX view shows (the CSV has every level).
SHOWN_LEVELS = (0.5, 0.8, 0.95, 0.99)


def _scene(s: str) -> str:
    return SCENE_LABELS.get(s, s)


def levels_view(df: pd.DataFrame):
    """One row per (matcher, scene fitted -> scene tested, model); a column per shown level (coverage with its
    block-bootstrap s.e.), the kept share and the median width at 0.95 (mm)."""
    rows = []
    for (m, f, t, model), g in df.groupby(["matcher", "scene_fit", "scene_test", "model"], sort=False):
        by = g.set_index("level")
        row = {"group_tex": f"{MATCHER_LABELS.get(m, m)}",
               "fit_test": f"{SCENE_SHORT.get(f, f)}$\\to${SCENE_SHORT.get(t, t)}",
               "fit_test_html": f"{_scene(f)} -> {_scene(t)}", "model": MODEL_LABELS.get(model, model),
               "kept": float(by["kept_fraction"].iloc[0])}
        for v in SHOWN_LEVELS:
            row[f"c{v}"], row[f"s{v}"] = (float(by.loc[v, "coverage"]), float(by.loc[v, "coverage_se"])) \
                if v in by.index else (np.nan, np.nan)
        row["width"] = float(by.loc[0.95, "median_width_m"]) * 1e3 if 0.95 in by.index else np.nan
        rows.append(row)
    shown = pd.DataFrame(rows)
    shown["group_tex_html"] = shown["group_tex"]
    cols = [Column("fit$\\to$test", "fitted -> tested", lambda r, latex: r["fit_test"] if latex
                   else r["fit_test_html"], "l"),
            Column("Model", "model", lambda r, latex: r["model"].replace("%", r"\%") if latex else r["model"],
                   r">{\raggedright\arraybackslash}p{2.8cm}")]
    for v in SHOWN_LEVELS:
        cols.append(Column(f"{v:g}", f"{v:g}", lambda r, latex, v=v: value_se(r[f"c{v}"], r[f"s{v}"], latex)))
    cols += [Column("kept", "kept", lambda r, latex: number(r["kept"], 2, latex)),
             Column("width [mm]", "median width at 0.95 [mm]", lambda r, latex: number(r["width"], 2, latex))]
    return shown, cols, "group_tex"


def sparsification_view(df: pd.DataFrame):
    """One row per scene, matcher and confidence: the areas (px) and the ratio to the optimum."""
    shown = df.copy()
    shown["group_tex"] = [_scene(s) for s in shown["scene"]]
    shown["group_tex_html"] = shown["group_tex"]
    label = {"per_match": "per-match scale", "edge_distance": "edge distance"}
    cols = [Column("Matcher", "matcher", lambda r, latex: MATCHER_LABELS.get(r["matcher"], r["matcher"]), "l"),
            Column("Confidence", "confidence", lambda r, latex: label.get(r["confidence"], r["confidence"]), "l"),
            Column("AUC [px]", "AUC [px]", lambda r, latex: number(r["auc_px"], 3, latex)),
            Column("opt. [px]", "optimal [px]", lambda r, latex: number(r["auc_optimal_px"], 3, latex)),
            Column("rand. [px]", "random [px]", lambda r, latex: number(r["auc_random_px"], 3, latex)),
            Column("AUC/opt.", "AUC / optimal", lambda r, latex: number(r["ratio_to_optimal"], 3, latex)),
            Column("matches", "matches", lambda r, latex: str(int(r["matches"])))]
    return shown, cols, "group_tex"


def _dev(g: pd.DataFrame) -> tuple[float, float]:
    """The largest |coverage - level| and the largest in units of its s.e."""
    d = (g["coverage"] - g["level"]).abs()
    return float(d.max()), float((d / g["coverage_se"]).max())


def levels_paragraph(levels: pd.DataFrame, sparsification: pd.DataFrame, matches: pd.DataFrame, bins: int) -> str:
    """The chapter's paragraph on per-match uncertainty (LaTeX), every number from the three tables
    (``matches``: table ``realdata_levels_matches``, for the scenes' scales; ``bins``: the conformal classes)."""
    held = levels[levels["held_out"] & (levels["scene_fit"] != "both")]
    cross = levels[~levels["held_out"]]
    pm, rob, scr = (held[held["model"] == k] for k in ("per_match", "robust", "screened"))
    pm_dev, pm_dev_se = _dev(pm)
    at = lambda g, v: g[np.isclose(g["level"], v)]  # noqa: E731
    scales = matches.groupby("scene")["scale"].first()
    scenes = ", ".join(f"{_scene(s)} at 1/{int(k)}" for s, k in scales.items())
    conf, scr95 = at(held[held["model"] == "per_match_confident"], 0.95), at(scr, 0.95)
    key = ["scene_fit", "scene_test", "matcher"]
    pair = conf.merge(scr95, on=key, suffixes=("_pm", "_scr"))
    narrower = int((pair["median_half_width_px_pm"] <= pair["median_half_width_px_scr"]).sum())
    cross95 = at(cross[cross["model"] == "per_match"], 0.95)
    names = sorted(set(cross95["scene_fit"]))
    directions = "; ".join(f"fitted on {_scene(a)}, {_span(cross95[cross95['scene_fit'] == a]['coverage'])}"
                           for a in names)
    tails = ", ".join(f"{number(100 * np.mean(np.abs(g['error_px']) > 1), 2)}~\\% of {_scene(s)}'s"
                      for s, g in matches.groupby("scene"))
    pooled95 = at(levels[(levels["scene_fit"] == "both") & (levels["model"] == "per_match_default")], 0.95)
    default_cross95 = at(cross[cross["model"] == "per_match_default"], 0.95)
    sp = sparsification.set_index(["scene", "matcher", "confidence"])["ratio_to_optimal"]
    blocks = levels["bootstrap_block_px"]
    return (
        f"Two real scenes ({scenes}) and three matchers (the project's NCC matcher, OpenCV's SGBM and BM) test "
        f"the intervals at every level (Table~\\ref{{tab:stereo-uq-realdata-levels}}, "
        f"Fig.~\\ref{{fig:suq-realdata-levels}}). Each model is fitted on one checkerboard half of a scene "
        f"and measured on the other half and on the whole other scene; every standard error is a spatial block "
        f"bootstrap over squares of {_span(blocks, 2)}~px, at least the correlation length of the misses. "
        f"A Gaussian of the robust core sigma covers {_span(at(rob, 0.5)['coverage'])} at a nominal 0.5 and "
        f"{_span(at(rob, 0.95)['coverage'])} at 0.95; the screened recipe, fitted at 0.95 and handed on as a "
        f"Gaussian sigma, covers {_span(at(scr, 0.95)['coverage'])} at 0.95 but {_span(at(scr, 0.5)['coverage'])} "
        f"at 0.5 and {_span(at(scr, 0.99)['coverage'])} at 0.99: a sigma calibrated at one level is wrong at the "
        f"others. A per-match scale from the matcher's own evidence (distance to its own depth edges, texture, "
        f"left-right disagreement, and the NCC matcher's peak ratio), calibrated by split conformal prediction in "
        f"{int(bins)} classes of that scale, covers every level within {number(pm_dev, 2)} held out (at most "
        f"{number(pm_dev_se, 2)} standard errors), on both scenes and all three matchers. At the share of matches "
        f"the screened recipe keeps, its median interval is no wider than the recipe's in {narrower} of "
        f"{len(pair)} cases. Across scenes it covers, at 0.95, {directions}: the scenes' errors differ more than "
        f"the evidence explains (beyond 1~px: {tails} matches). The default for a user without ground truth uses "
        f"only what every user has, the map's own edges and the left image's texture; fitted on both scenes it "
        f"covers {_span(pooled95['coverage'])} at 0.95 on their held-out halves, and fitted on one scene "
        f"{_span(default_cross95['coverage'])} on the other. As a confidence measure the per-match "
        f"scale's sparsification curve has {_span(sp.xs('per_match', level='confidence'))} times the optimal area, "
        f"the edge distance alone {_span(sp.xs('edge_distance', level='confidence'))} times. Not modelled: the "
        f"spatial correlation of the errors within a surface (a filter fusing neighbouring points treats them as "
        f"independent) and scenes unlike the two shipped ones; the ground truth's integer rounding "
        f"and the JPEG compression of the Aloe views are part of what is measured."
    )
