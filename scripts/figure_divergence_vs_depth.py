"""Figure `divergence_vs_depth`: Gaussian KL divergence (both directions) of each method from MC vs depth.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/figures/divergence_vs_depth.pdf/.png.
"""

from stereo_uq import plotting


def main(metrics_paths, pdf, png):
    plotting.use_style()
    df = plotting.load_tables(metrics_paths, "metrics")
    fig, _ = plotting.sweep_figure(df, "z_true_m", "true depth Z [m]", [
        dict(y="kl_mc_method_nats", yerr="kl_mc_method_nats_se", ylabel="KL(MC || method) [nats]", yscale="log"),
        dict(y="kl_method_mc_nats", yerr="kl_method_mc_nats_se", ylabel="KL(method || MC) [nats]", yscale="log"),
    ], title="Divergence from the MC Gaussian (error bars: jackknife MC standard error)")
    plotting.save_figure(fig, pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png)
