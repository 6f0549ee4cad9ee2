"""Figure `divergence_vs_depth`: the Hellinger distance of each method's Gaussian to the exact distribution,
and the moment KL divergence on the declared estimand, vs depth.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/figures/divergence_vs_depth.pdf/.png.
"""

import matplotlib.pyplot as plt
import numpy as np

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(metrics_paths, pdf, png, hellinger_max, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df = io.load_tables(metrics_paths, "metrics")
    kl = df.loc[df["representation"] == "cartesian", "kl_mc_method_nats"]
    kl_lo = 10 ** np.floor(np.log10(max(kl[kl > 0].min(), 1e-12)))
    floor = df.drop_duplicates(["scenario", "point_id"]).sort_values("z_true_m")
    fig, axes = plotting.sweep_figure(df, "z_true_m", "true depth $Z$ [m]", [
        dict(y="hellinger_exact", yerr="hellinger_exact_se", ylabel="Hellinger to exact", yscale="log",
             ylim=plotting.HELLINGER_YLIM, ref=hellinger_max, ref_label=f"trust limit {hellinger_max:g}"),
        # the KL of an inverse-depth Gaussian is in its own coordinates: not comparable, so not drawn
        dict(y="kl_mc_method_nats", yerr="kl_mc_method_nats_se", ylabel=r"KL(MC $\|$ method) [nats]", yscale="log",
             representation="cartesian", ylim=(kl_lo, 10.0)),
    ])
    axes[0].plot(floor["z_true_m"], floor["hellinger_exact_mc_gaussian"], color=plotting.MC_COLOUR, lw=4, alpha=0.3,
                 zorder=0)
    handles, labels = fig.legends[0].legend_handles, [t.get_text() for t in fig.legends[0].texts]
    fig.legends[0].remove()
    handles.append(plt.Line2D([], [], color=plotting.MC_COLOUR, lw=4, alpha=0.3))
    labels.append("MC-moment Gaussian")
    plotting.legend_below(fig, handles, labels, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png, snakemake.params.hellinger_max,
         page=snakemake.params.page,
         log_path=snakemake.log[0])
