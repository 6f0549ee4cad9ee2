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

__all__ = ["noise_view", "coverage_view", "realdata_paragraph", "SIGMA_LABELS", "REAL_METHOD_LABELS"]

SIGMA_LABELS = {"robust": "robust sigma (scaled MAD)", "std": "plain std",
                "calibrated": "calibrated (held-out 95 % quantile)",
                "synthetic_gaussian": "control: Gaussian noise of the robust sigma"}
REAL_METHOD_LABELS = METHOD_SHORT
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
        f"{_span(pick('synthetic_gaussian'), 2)}: the gap from {level:g} is the noise model's, not the "
        f"propagator's. The plain standard deviation gives {_span(pick('std'), 2)}, over-covering the inliers "
        f"to pay for the outliers. A sigma calibrated on held-out matches (the {pct}~\\% quantile of $|e|$ over "
        f"$z_{{{0.5 + level / 2:g}}}$, {_span(coverage[coverage['sigma_choice'] == 'calibrated']['sigma_d_px'], 2)}~px) "
        f"gives {_span(pick('calibrated'), 2)}: for honest {pct}~\\% regions with such a matcher, inflate the "
        f"pixel sigma to the calibrated value, or model the outliers."
    )
