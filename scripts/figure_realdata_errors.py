"""Figure `realdata_errors`: the matcher's disparity errors on the real pair, per scale: histogram with the
Gaussian of the robust sigma (top), normal QQ plot of the errors over the robust sigma (bottom).

Input: results/realdata/matches.parquet. Outputs: report/figures/realdata_errors.pdf/.png.
"""

import numpy as np

from stereo_uq.core.distributions import norm_pdf, norm_ppf
from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.realdata.errors import robust_sigma
from stereo_uq.report import plotting

LIM = 3.0  # px shown in the histogram; errors beyond are counted at the edges


def main(matches_path, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    m, _ = io.read_table(matches_path, "realdata_matches")
    m = m[m["accepted"]]
    scales = sorted(set(m["scale"]))
    fig, axes = plotting.subplots(2, len(scales), aspect=0.62, squeeze=False)
    for j, s in enumerate(scales):
        e = m.loc[m["scale"] == s, "error_px"].to_numpy()
        sr = robust_sigma(e)
        ax = axes[0, j]
        bins = np.linspace(-LIM, LIM, 49)
        counts, _ = np.histogram(np.clip(e, -LIM, LIM), bins)
        ax.stairs(counts, bins, color="0.45", fill=True, alpha=0.6, label="matches")
        xx = np.linspace(-LIM, LIM, 400)
        ax.plot(xx, e.size * (bins[1] - bins[0]) * norm_pdf(xx, np.median(e), sr), color=plotting.MC_COLOUR,
                label="Gaussian of the robust sigma")
        ax.set_yscale("log")
        ax.set_ylim(0.5, None)
        ax.set_title(f"scale 1/{s}: {e.size} matches\n" + f"robust $\\sigma_d$ = {sr:.2g} px", fontsize="small")
        ax.set_xlabel("disparity error $e$ [px]")
        q = np.sort(e / sr)
        p = (np.arange(1, q.size + 1) - 0.5) / q.size
        ax = axes[1, j]
        ax.plot(norm_ppf(p), q, ".", ms=2, color="0.3", label="errors / robust sigma")
        ax.plot([-4, 4], [-4, 4], color=plotting.MC_COLOUR, label="Gaussian of the robust sigma")
        ax.set_yscale("symlog", linthresh=3)  # the core linear, the tails (tens of sigmas) compressed
        ax.set_xlabel("normal quantile")
    axes[0, 0].set_ylabel("count (log)")
    axes[1, 0].set_ylabel(r"$e / \hat\sigma_d$")
    plotting.legend_below(fig, ncol=4)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(snakemake.input.matches, snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
