"""Figure `realdata_locking`: the inliers' disparity error against the fractional part of the true
disparity (pixel locking), binned means with standard errors and the fitted first harmonic, per scale.

Input: results/realdata/matches.parquet. Outputs: report/figures/realdata_locking.pdf/.png.
"""

import numpy as np

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.realdata.errors import locking_fit
from stereo_uq.report import plotting

BINS = 8


def main(matches_path, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    m, _ = io.read_table(matches_path, "realdata_matches")
    m = m[m["accepted"] & (m["error_px"].abs() <= 1.0)]
    fig, ax = plotting.subplots(1, 1, aspect=0.5)
    markers = "osD^v"
    for k, (s, g) in enumerate(m.groupby("scale", sort=True)):
        phi = g["d_true_px"].to_numpy() % 1.0
        e = g["error_px"].to_numpy()
        idx = np.minimum((phi * BINS).astype(int), BINS - 1)
        centres = (np.arange(BINS) + 0.5) / BINS
        mean = np.array([e[idx == b].mean() if (idx == b).sum() > 1 else np.nan for b in range(BINS)])
        se = np.array([e[idx == b].std(ddof=1) / np.sqrt((idx == b).sum()) if (idx == b).sum() > 1 else np.nan
                       for b in range(BINS)])
        colour = f"C{k}"
        ax.errorbar(centres + 0.01 * (k - 1), mean, yerr=se, color=colour, marker=markers[k % 5], ms=3.5, ls="none",
                    label=f"scale 1/{s} ({e.size} inliers)")
        coef = locking_fit(e, g["d_true_px"].to_numpy())
        t = np.linspace(0, 1, 200)
        ax.plot(t, coef[0] * np.sin(2 * np.pi * t) + coef[1] * np.cos(2 * np.pi * t) + coef[2], color=colour, lw=0.9)
    ax.axhline(0, color="k", lw=0.6)
    ax.set_xlabel("fractional part of the true disparity")
    ax.set_ylabel("error $e$ of inliers [px]")
    ax.set_xlim(0, 1)
    plotting.legend_below(fig, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.matches, snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
