"""Figure `coverage_vs_depth`: fraction of MC samples inside each method's ellipsoid vs depth.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/figures/coverage_vs_depth.pdf/.png.
"""

from stereo_uq import io, plotting


def main(metrics_paths, pdf, png, trust_coverage_min):
    plotting.use_style()
    df = io.load_tables(metrics_paths, "metrics")
    level = float(df["coverage_level"].iloc[0])
    fig, axes = plotting.sweep_figure(df, "z_true_m", "true depth Z [m]", [
        dict(y="coverage", yerr="coverage_se", ylabel=f"coverage of the {100 * level:.0f} % ellipsoid", ref=level,
             ref_label=f"nominal {level:.2f}", mark_unstable=False),
    ], figsize=(5.0, 3.2), title="Coverage of MC samples (error bars: binomial standard error)")
    axes[0].axhline(trust_coverage_min, color="0.4", lw=0.8, ls=":", label=f"trust threshold {trust_coverage_min}")
    axes[0].legend(fontsize=7, loc="lower left")
    plotting.save_figure(fig, pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png, snakemake.params.trust_coverage_min)
