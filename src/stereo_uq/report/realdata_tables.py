"""The real-data tables as a thesis reader sees them, and the chapter's paragraph on them.

Layer: reporting. Views for :func:`stereo_uq.report.tables.write_table_files` of the tables
``realdata_noise`` and ``realdata_coverage`` (:mod:`stereo_uq.realdata.stages`), and
:func:`realdata_paragraph`, whose every number comes from those tables.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.propagation.registry import REFERENCE, REGISTRY
from stereo_uq.report.labels import METHOD_SHORT
from stereo_uq.report.numfmt import number, value_se
from stereo_uq.report.tables import Column

__all__ = ["noise_view", "coverage_view", "realdata_paragraph", "SIGMA_LABELS", "REAL_METHOD_LABELS",
           "screening_view", "edge_classes_view", "screening_paragraph", "SCREENING_LABELS"]

SIGMA_LABELS = {"robust": "robust sigma (scaled MAD)", "std": "plain std",
                "calibrated": "calibrated (held-out 95 % quantile)",
                "synthetic_gaussian": "control: Gaussian noise of the robust sigma"}
REAL_METHOD_LABELS = METHOD_SHORT
SCREENING_LABELS = {"robust": "robust core sigma", "calibrated": "calibrated globally",
                    "per_class": "calibrated per edge class", "screened": "screened, then calibrated"}
_SHORT = {m.name: m.abbrev for m in (*REGISTRY.values(), REFERENCE)}


def _n(col, digits=3):
    return lambda r, latex: number(r[col], digits, latex)


#: The rows of the LaTeX view of ``realdata_noise`` (one column per scale): column, header, digits.
_NOISE_ROWS = (("matches", "matches", 0), ("rejected_fraction", "rejected fraction", 2),
               ("median_error_px", r"median error [px]", 2),
               ("robust_sigma_d_px", r"robust $\sigma_d$ [px]", 3),
               ("std_d_px", r"plain std of $e$ [px]", 3), ("frac_abs_gt_1px", r"fraction $|e| > 1$ px", 2),
               ("frac_abs_gt_3px", r"fraction $|e| > 3$ px", 2), ("excess_kurtosis", "excess kurtosis", 2),
               ("locking_amplitude_px", "pixel-locking amplitude [px]", 2))


def noise_view(df: pd.DataFrame):
    """The statistics as rows and the scales as columns (ten statistics do not fit a page across)."""
    scales = [int(s) for s in df["scale"]]
    rows = []
    for col, tex, digits in _NOISE_ROWS:
        row = {"statistic": tex, "statistic_html": col}
        for s, v in zip(scales, df[col]):
            row[f"s{s}"] = str(int(v)) if digits == 0 else number(v, max(digits, 2))
            row[f"h{s}"] = str(int(v)) if digits == 0 else number(v, max(digits, 2), False)
        rows.append(row)
    cols = [Column("Statistic", "statistic", lambda r, latex: r["statistic"] if latex else r["statistic_html"], "l")]
    cols += [Column(f"scale 1/{s}", f"scale 1/{s}", lambda r, latex, s=s: r[f"s{s}"] if latex else r[f"h{s}"])
             for s in scales]
    return pd.DataFrame(rows), cols, None


def coverage_view(df: pd.DataFrame):
    """One row per scale and sigma choice, one column per method (coverage with its s.e.)."""
    methods = list(dict.fromkeys(df["method"]))
    wide = df.pivot_table(index=["scale", "sigma_choice"], columns="method", values=["coverage", "coverage_se"],
                          sort=False)
    rows = []
    for (scale, choice), r in wide.iterrows():
        g = df[(df["scale"] == scale) & (df["sigma_choice"] == choice)]
        row = {"scale": scale, "sigma_choice": SIGMA_LABELS.get(choice, choice), "sigma_d_px": g["sigma_d_px"].iloc[0],
               "matches": int(g["matches"].iloc[0])}
        for m in methods:
            row[f"c_{m}"], row[f"s_{m}"] = r[("coverage", m)], r[("coverage_se", m)]
        rows.append(row)
    shown = pd.DataFrame(rows)
    shown["group_tex"] = [f"scale 1/{int(s)}: {int(n)} matches" for s, n in zip(shown["scale"], shown["matches"])]
    shown["group_tex_html"] = shown["group_tex"]
    cols = [Column("Sigma given", "sigma given", lambda r, latex: r["sigma_choice"].replace("%", r"\%")
                   if latex else r["sigma_choice"], r">{\raggedright\arraybackslash}p{3.4cm}"),
            Column(r"$\sigma_d$ [px]", "sigma_d [px]", _n("sigma_d_px", 3))]
    for m in methods:
        cols.append(Column(_SHORT.get(m, m), REAL_METHOD_LABELS.get(m, m),
                           lambda r, latex, m=m: value_se(r[f"c_{m}"], r[f"s_{m}"], latex)))
    return shown, cols, "group_tex"


def screening_view(df: pd.DataFrame):
    """One row per matcher, scale and sigma choice: sigma, screening distance, kept share, held-out coverage,
    widths (mm)."""
    shown = df.copy()
    shown["group_tex"] = [f"{m} matches, scale 1/{int(s)} (checkerboard of {int(b)} px squares)"
                          for m, s, b in zip(shown["matcher"], shown["scale"], shown["block_px"])]
    shown["group_tex_html"] = shown["group_tex"]
    mm = lambda col: lambda r, latex: number(1e3 * r[col], 3, latex)  # noqa: E731
    cols = [Column("Recipe", "recipe", lambda r, latex: r["sigma_choice"].replace("_", " "), "l"),
            Column(r"$\sigma_d$ [px]", "sigma_d [px]", _n("sigma_d_px", 3)),
            Column(r"screen [px]", "screen [px]", _n("screen_min_edge_px", 2)),
            Column("kept", "kept", _n("kept_fraction", 2)),
            Column("coverage", "coverage", lambda r, latex: value_se(r["coverage"], r["coverage_se"], latex)),
            Column("median [mm]", "median width [mm]", mm("median_width_m")),
            Column("mean [mm]", "mean width [mm]", mm("mean_width_m")),
            Column("matches", "matches", lambda r, latex: str(int(r["matches"])))]
    return shown, cols, "group_tex"


def edge_classes_view(df: pd.DataFrame):
    """One row per matcher, scale and edge-distance class."""
    shown = df.copy()
    shown["group_tex"] = [f"{m} matches, scale 1/{int(s)}" for m, s in zip(shown["matcher"], shown["scale"])]
    shown["group_tex_html"] = shown["group_tex"]

    def _cls(r, latex):
        hi = r["edge_max_px"]
        return f"{number(r['edge_min_px'], 2, latex)}--{number(hi, 2, latex)}" if np.isfinite(hi) else \
            f"{number(r['edge_min_px'], 2, latex)} and more"

    cols = [Column("edge distance [px]", "edge distance [px]", _cls, "l"),
            Column("matches", "matches", lambda r, latex: str(int(r["matches"]))),
            Column(r"robust $\sigma_d$ [px]", "robust sigma_d [px]", _n("robust_sigma_d_px", 3)),
            Column("std [px]", "std [px]", _n("std_d_px", 3)),
            Column(r"$|e| > 1$ px", "|e| > 1 px", _n("frac_abs_gt_1px", 2)),
            Column(r"95 \% of $|e|$ [px]", "95 % of |e| [px]", _n("abs_error_q95_px", 3))]
    return shown, cols, "group_tex"


def screening_paragraph(screening: pd.DataFrame, classes: pd.DataFrame, level: float) -> str:
    """The chapter's paragraph on where the real errors come from and which recipe gives honest regions
    (LaTeX), every number from tables ``realdata_screening`` and ``realdata_edge_classes``."""
    pct = f"{100 * level:g}"
    base = int(screening["scale"].min())
    sc = screening[(screening["matcher"] == "dense") & (screening["scale"] == base)].set_index("sigma_choice")
    cl = classes[(classes["matcher"] == "dense") & (classes["scale"] == base)]
    near, far = cl.iloc[0], cl.iloc[-1]
    corner = classes[(classes["matcher"] == "corner") & (classes["scale"] == base)]
    near_share = float(corner[corner["edge_max_px"] <= 8]["matches"].sum() / corner["matches"].sum())
    scr = screening[screening["sigma_choice"] == "screened"]
    cov = lambda c: value_se(sc.loc[c, "coverage"], sc.loc[c, "coverage_se"])  # noqa: E731
    width = lambda c: number(1e3 * sc.loc[c, "median_width_m"], 2)  # noqa: E731
    return (
        f"Where do the real errors come from? The project's matcher in dense mode (every node of a grid, "
        f"{int(sc.loc['robust', 'matches'])} held-out matches at scale "
        f"1/{base}) shows a core plus outliers at depth edges: by distance to the nearest jump of the matcher's "
        f"own disparity map (no ground truth), the robust sigma falls from {number(near['robust_sigma_d_px'], 2)}~px "
        f"within {number(near['edge_max_px'], 2)}~px of an edge to {number(far['robust_sigma_d_px'], 2)}~px beyond "
        f"{number(far['edge_min_px'], 2)}~px, and the share of errors beyond 1~px from "
        f"{number(100 * near['frac_abs_gt_1px'], 2)}~\\% to {number(100 * far['frac_abs_gt_1px'], 2)}~\\% "
        f"(Table~\\ref{{tab:stereo-uq-realdata-edge-classes}}); {number(100 * near_share, 2)}~\\% of the corner "
        f"matches lie within 8~px of an edge, so a corner matcher samples the worst pixels. "
        f"Fitted on one half of the image (a checkerboard) and measured on the other "
        f"(Table~\\ref{{tab:stereo-uq-realdata-screening}}), the linearised {pct}~\\% depth interval with the robust "
        f"core sigma covers {cov('robust')} at a median width of {width('robust')}~mm; a globally calibrated sigma "
        f"({number(sc.loc['calibrated', 'sigma_d_px'], 2)}~px) covers {cov('calibrated')} but at {width('calibrated')}~mm; "
        f"per edge class {cov('per_class')} at {width('per_class')}~mm. Dropping the matches within "
        f"{number(sc.loc['screened', 'screen_min_edge_px'], 2)}~px of an edge and calibrating the sigma of the rest "
        f"({number(sc.loc['screened', 'sigma_d_px'], 2)}~px) covers {cov('screened')} at {width('screened')}~mm, "
        f"keeping {number(100 * sc.loc['screened', 'kept_fraction'], 2)}~\\% of the matches "
        f"(over every matcher mode and scale: {_span(scr['coverage'], 2)} at {_span(1e3 * scr['median_width_m'], 2)}~mm, "
        f"keeping {_span(100 * scr['kept_fraction'], 2)}~\\%). That is the recipe: screen by edge distance, flag the "
        f"near-edge matches as not trusted rather than give them a covariance that pretends, and give the rest "
        f"the screened sigma; what is left unmodelled is the near-edge matches themselves."
    )


def _span(values, digits=2) -> str:
    lo, hi = float(np.min(values)), float(np.max(values))
    a, b = number(lo, digits), number(hi, digits)
    return a if a == b else f"{a}--{b}"


def realdata_paragraph(noise: pd.DataFrame, coverage: pd.DataFrame, level: float, dataset: str) -> str:
    """The chapter's paragraph on the real pair (LaTeX), every number from the two tables."""
    cov = coverage.set_index(["sigma_choice", "method", "scale"])["coverage"]
    pick = lambda choice: cov.xs(choice, level="sigma_choice")  # noqa: E731
    base = int(noise["scale"].min())
    nb = noise.set_index("scale").loc[base]
    pct = f"{100 * level:g}"
    control_se = coverage[coverage["sigma_choice"] == "synthetic_gaussian"]["coverage_se"]
    return (
        f"On a real rectified pair with sub-pixel ground truth ({dataset}), a plain sub-pixel NCC matcher with "
        f"left-right and peak-ratio checks makes disparity errors whose robust standard deviation "
        f"($1.4826\\,\\mathrm{{MAD}}$) is {_span(noise['robust_sigma_d_px'], 2)}~px over the scales "
        f"1/{'--1/'.join(str(int(s)) for s in noise['scale'])}, but whose tails are heavy: "
        f"{_span(100 * noise['frac_abs_gt_1px'], 2)}~\\% of the errors exceed 1~px, the excess kurtosis is "
        f"{_span(noise['excess_kurtosis'], 2)}, and the plain standard deviation is "
        f"{_span(noise['std_d_px'], 2)}~px ({int(nb['matches'])} matches at scale 1/{base}). "
        f"With the robust sigma every method's {pct}~\\% depth interval covers only "
        f"{_span(pick('robust'), 2)} of the true depths (linearisation, the unscented transform, inverse depth and "
        f"Monte Carlo alike), while the same points with synthetic Gaussian noise of that sigma are covered "
        f"{_span(pick('synthetic_gaussian'), 3)} on average over {_seeds(coverage)} seeds of the noise (standard "
        f"errors {_span(control_se, 1)}): the gap from {level:g} is the noise model's, not the "
        f"propagator's. The plain standard deviation gives {_span(pick('std'), 2)}, over-covering the inliers "
        f"to pay for the outliers. A sigma calibrated on held-out matches (the {pct}~\\% quantile of $|e|$ over "
        f"$z_{{{0.5 + level / 2:g}}}$, {_span(coverage[coverage['sigma_choice'] == 'calibrated']['sigma_d_px'], 2)}~px) "
        f"gives {_span(pick('calibrated'), 2)}: honest on average, at the price of intervals several times wider "
        f"than the core needs. The outliers have a place, though, and a recipe that uses it follows."
    )


def _seeds(coverage: pd.DataFrame) -> str:
    n = coverage[coverage["sigma_choice"] == "synthetic_gaussian"]["seeds"]
    return str(int(n.min())) if n.min() == n.max() else f"{int(n.min())}--{int(n.max())}"
