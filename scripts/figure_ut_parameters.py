"""Figure `ut_parameters`: the UT's error over alpha, beta and kappa on the depth sweep.

Left: KL(MC || UT) averaged over the depth points with 5 < d/sigma_d <= 20 (the non-linear but
MC-stable range); right: the sigma_Z ratio there. Error bars: MC standard error of the average.
Inputs: results/ut_parameters/{depth sweeps}.parquet. Outputs: report/figures/ut_parameters.pdf/.png.
"""

import matplotlib.pyplot as plt
import numpy as np

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(study_paths, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df = io.load_tables(study_paths, "ut_parameters")
    # points where every combination is defined, so each average is over the same points
    defined = df.groupby("point_id")["method_valid"].transform("all")
    df = df[defined]
    band = df[(df["d_over_sigma_d"] > 5) & (df["d_over_sigma_d"] <= 20) & ~df["moments_unstable"]]
    if band.empty:  # small configs: fall back to every stable point
        band = df[~df["moments_unstable"]]
    fig, axes = plotting.subplots(1, 2, aspect=0.6)
    styles = ["-", "--", ":", "-."]
    colours = plt.get_cmap("viridis")(np.linspace(0, 0.85, df["kappa"].nunique()))
    for bi, (beta, gb) in enumerate(band.groupby("beta")):
        for ki, (kappa, g) in enumerate(gb.groupby("kappa")):
            agg = g.groupby("alpha").agg(kl=("kl_mc_method_nats", "mean"), std=("std_ratio_z", "mean"),
                                          kl_se=("kl_mc_method_nats_se", lambda s: np.sqrt((s**2).sum()) / len(s)),
                                          std_se=("std_ratio_z_se", lambda s: np.sqrt((s**2).sum()) / len(s)))
            kw = dict(color=colours[ki], ls=styles[bi % 4], marker="o", ms=3,
                      label=fr"$\beta$={beta:g}, $\kappa$={kappa:g}")
            axes[0].errorbar(agg.index, agg["kl"], yerr=agg["kl_se"], **kw)
            axes[1].errorbar(agg.index, agg["std"], yerr=agg["std_se"], **kw)
    axes[0].set_yscale("log")
    axes[0].set_ylabel("mean KL(MC || UT) [nats]")
    axes[1].axhline(1.0, color="k", lw=0.8)
    axes[1].set_ylabel(r"mean $\sigma_Z$ UT / $\sigma_Z$ MC")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel(r"UT spread $\alpha$")
    plotting.legend_below(fig, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.study), snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
