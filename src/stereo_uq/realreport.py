"""The real-data tables as a thesis reader sees them, and the chapter's paragraph on them.

Layer: reporting. Views for :func:`stereo_uq.tables.write_table_files` of the tables
``realdata_noise`` and ``realdata_coverage`` (:mod:`stereo_uq.realdata`), and
:func:`realdata_paragraph`, whose every number comes from those tables.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from .labels import METHOD_SHORT
from .numfmt import number, value_se
from .tables import Column

__all__ = ["noise_view", "coverage_view", "realdata_paragraph", "SIGMA_LABELS", "REAL_METHOD_LABELS"]

SIGMA_LABELS = {"robust": "robust sigma (1.4826 MAD)", "std": "plain std",
                "calibrated": "calibrated (held-out 95 % quantile)",
                "synthetic_gaussian": "control: Gaussian noise of the robust sigma"}
REAL_METHOD_LABELS = {**METHOD_SHORT, "monte_carlo": "Monte Carlo"}


def _n(col, digits=3):
    return lambda r, latex: number(r[col], digits, latex)


def noise_view(df: pd.DataFrame):
    cols = [Column("Scale", "scale", lambda r, latex: f"1/{int(r['scale'])}", "l"),
            Column("Matches", "matches", lambda r, latex: str(int(r["matches"]))),
            Column("Rejected", "rejected", _n("rejected_fraction", 2)),
            Column(r"Median $e$ [px]", "median e [px]", _n("median_error_px", 2)),
            Column(r"$\hat\sigma_d$ robust [px]", "robust sigma_d [px]", _n("robust_sigma_d_px", 3)),
            Column(r"$\sigma_d$ std [px]", "std sigma_d [px]", _n("std_d_px", 3)),
            Column(r"$|e| > 1$ px", "|e| > 1 px", _n("frac_abs_gt_1px", 2)),
            Column(r"$|e| > 3$ px", "|e| > 3 px", _n("frac_abs_gt_3px", 2)),
            Column("Excess kurtosis", "excess kurtosis", _n("excess_kurtosis", 2)),
            Column("Locking [px]", "locking amplitude [px]", _n("locking_amplitude_px", 2))]
    return df, cols, None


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
    cols = [Column("Sigma given to the methods", "sigma given", lambda r, latex: r["sigma_choice"].replace("%", r"\%")
                   if latex else r["sigma_choice"], r">{\raggedright\arraybackslash}p{3.6cm}"),
            Column(r"$\sigma_d$ [px]", "sigma_d [px]", _n("sigma_d_px", 3))]
    for m in methods:
        cols.append(Column(REAL_METHOD_LABELS.get(m, m), REAL_METHOD_LABELS.get(m, m),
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
