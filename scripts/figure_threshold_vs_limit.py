"""Figure `threshold_vs_limit`: the threshold d/sigma_d of each method against the limit of each trust
criterion (coverage of the 95 % ellipsoid 0.80-0.94; Hellinger distance 0.02-0.3), from the run's curves:
what choosing the chapter's limits does.

Input: results/regime/curves.parquet. Outputs: report/figures/threshold_vs_limit.pdf/.png.
"""

import numpy as np

from stereo_uq.core.joblog import setup_logging
from stereo_uq.evaluation.thresholds import crossing, level_column
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting
from stereo_uq.trust.curves import curves_at


def main(curves_path, pdf, png, coverage_min, hellinger_max, level, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df, _ = io.read_table(curves_path, "regime_curves")
    df = curves_at(df, 0.0, "gaussian")  # the chapter's noise; the other curve sets: table regime_invariance
    fig, axes = plotting.subplots(1, 2, aspect=0.5)
    panels = ((axes[0], level_column(level), "below", np.linspace(0.80, 0.94, 29), coverage_min,
               f"coverage limit ({100 * level:g} % ellipsoid)"),
              (axes[1], "hellinger_exact", "above", np.geomspace(0.02, 0.3, 29), hellinger_max, "Hellinger limit"))
    for ax, col, bad, limits, chosen, xlabel in panels:
        for method, g in df.groupby("method", sort=False):
            g = g[g["method_valid"]]
            x, y = g["d_over_sigma_d"].to_numpy(), g[col].to_numpy()
            k = [crossing(x, y, lim, bad) for lim in limits]
            k = np.where(np.isclose(k, x.min()), np.nan, k)  # trusted over the whole range: no threshold
            if np.isfinite(k).any():
                ax.plot(limits, k, color=plotting.method_colour(method), ls=plotting.method_linestyle(method),
                        label=plotting.short_label(method))
        ax.axvline(chosen, color="0.4", lw=0.8, ls=":", label="the chapter's limits")
        ax.set_xlabel(xlabel)
        ax.set_yscale("log")
    from matplotlib.ticker import FixedLocator, NullFormatter, ScalarFormatter

    axes[1].set_xscale("log")
    axes[1].xaxis.set_major_locator(FixedLocator([0.02, 0.05, 0.1, 0.2, 0.3]))
    axes[1].xaxis.set_minor_formatter(NullFormatter())
    for ax in axes:
        ax.yaxis.set_major_locator(FixedLocator([3, 4, 6, 10, 20, 40, 60]))
        ax.yaxis.set_minor_formatter(NullFormatter())
        ax.yaxis.set_major_formatter(ScalarFormatter())
    axes[1].xaxis.set_major_formatter(ScalarFormatter())
    axes[0].set_ylabel(r"threshold $k$ of $d/\sigma_d$")
    plotting.legend_below(fig, ncol=4)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.curves, snakemake.output.pdf, snakemake.output.png, p.coverage_min, p.hellinger_max,
         p.level, page=p.page, log_path=snakemake.log[0])
