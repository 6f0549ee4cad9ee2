"""Figure `bias_vs_depth`: depth bias of MC, each method and Sibley's second-order formula.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/figures/bias_vs_depth.pdf/.png.
"""


from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(metrics_paths, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df = io.load_tables(metrics_paths, "metrics")
    df = df[df["representation"] == "cartesian"]  # the Cartesian moments of an inverse-depth Gaussian do not exist
    fig, axes = plotting.subplots(1, 2, aspect=0.6)
    mc = df.drop_duplicates(["scenario", "point_id"]).sort_values("z_true_m")
    z = mc["z_true_m"]
    rel = 100 * (mc["mc_mean_z_m"] - z) / z
    axes[0].errorbar(z, rel, yerr=100 * mc["mc_mean_z_se_m"] / z, color=plotting.MC_COLOUR, marker="s", ms=3,
                     label="Monte Carlo (truth)")
    axes[0].plot(z, 100 / mc["d_over_sigma_d"] ** 2, "k--", lw=0.9, label=r"$Z\sigma_d^2/d^2$ (Sibley 2005)")
    for (m, v), g in df.groupby(["method", "variant"], sort=False):
        g = g.sort_values("z_true_m")
        axes[0].plot(g["z_true_m"], 100 * (g["method_mean_z_m"] - g["z_true_m"]) / g["z_true_m"],
                     color=plotting.method_colour(m), marker=plotting.method_marker(m), ms=3,
                     ls=plotting.method_linestyle(m), label=plotting.short_label(m, v))
    axes[0].set_yscale("symlog", linthresh=0.01)
    axes[0].set_ylabel(r"depth bias $(E[Z] - Z)/Z$ [%]")
    plotting.method_series(axes[1], df, "z_true_m", "rel_mean_err_z", "rel_mean_err_z_se", scale=100)
    axes[1].axhline(0, color="k", lw=0.8)
    axes[1].set_yscale("symlog", linthresh=0.01)
    axes[1].set_ylabel(r"method $-$ MC mean depth [% of $Z$]")
    for ax in axes:
        ax.set_xscale("log")
        ax.set_xlabel("true depth Z [m]")
    plotting.legend_below(fig, ncol=3)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
