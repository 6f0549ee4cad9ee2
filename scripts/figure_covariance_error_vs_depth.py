"""Figure `covariance_error_vs_depth`: depth standard-deviation ratio and relative covariance error vs depth.

Inputs: results/metrics/{rectified depth sweeps}.parquet. Outputs: report/figures/covariance_error_vs_depth.pdf/.png.
"""

from stereo_uq import io, plotting

FLOOR = 0.5  # sigma ratios below this (only where MC moments are unstable) are drawn on the axis edge


def main(metrics_paths, pdf, png):
    plotting.use_style()
    df = io.load_tables(metrics_paths, "metrics")
    df = df[df["representation"] == "cartesian"]  # covariances in metres only
    fig, axes = plotting.sweep_figure(df, "z_true_m", "true depth Z [m]", [
        dict(y="std_ratio_z", yerr="std_ratio_z_se", ylabel=r"$\sigma_Z$ method / $\sigma_Z$ MC", ref=1.0),
        dict(y="cov_rel_frobenius", yerr="cov_rel_frobenius_se", ylabel=r"$\|\Sigma - \Sigma_{MC}\|_F / \|\Sigma_{MC}\|_F$",
             yscale="log"),
    ], title="Covariance accuracy (error bars: jackknife MC standard error; < 1: over-confident)")
    low = df[df["std_ratio_z"] < FLOOR]
    for method, g in low.groupby("method"):
        axes[0].plot(g["z_true_m"], [FLOOR + 0.01] * len(g), "v", ms=6, color=plotting.method_colour(method))
    if len(low):
        axes[0].annotate(f"v: below {FLOOR} (MC moments unstable)", (0.02, 0.03), xycoords="axes fraction", fontsize=7)
    axes[0].set_ylim(FLOOR, 1.08)
    plotting.save_figure(fig, pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png)
