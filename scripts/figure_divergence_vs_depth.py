"""Figure `divergence_vs_depth`: the Hellinger distance of each method's Gaussian to the exact distribution,
and the moment KL divergence on the declared estimand, vs depth.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/figures/divergence_vs_depth.pdf/.png.
"""

from stereo_uq import io, plotting


def main(metrics_paths, pdf, png, hellinger_max):
    plotting.use_style()
    df = io.load_tables(metrics_paths, "metrics")
    fig, axes = plotting.sweep_figure(df, "z_true_m", "true depth Z [m]", [
        dict(y="hellinger_exact", yerr="hellinger_exact_se", ylabel="Hellinger distance to exact", yscale="log",
             ref=hellinger_max, ref_label=f"trust limit {hellinger_max:g}", mark_unstable=False),
        # the KL of an inverse-depth Gaussian is in its own coordinates: not comparable, so not drawn
        dict(y="kl_mc_method_nats", yerr="kl_mc_method_nats_se", ylabel="KL(MC || method) [nats]", yscale="log",
             representation="cartesian"),
    ], title="Divergence from the truth (error bars: MC standard error)")
    floor = df.drop_duplicates(["scenario", "point_id"]).sort_values("z_true_m")
    axes[0].plot(floor["z_true_m"], floor["hellinger_exact_mc_gaussian"], color=plotting.MC_COLOUR, lw=2.2,
                 alpha=0.5, label="Gaussian of the MC moments")
    axes[0].legend(fontsize=6, loc="lower right")
    plotting.save_figure(fig, pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png, snakemake.params.hellinger_max)
