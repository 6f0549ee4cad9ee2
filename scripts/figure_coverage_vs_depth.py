"""Figure `coverage_vs_depth`: fraction of MC samples inside each method's ellipsoid vs depth.

Inputs: results/metrics/{depth sweeps}.parquet. Outputs: report/figures/coverage_vs_depth.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(metrics_paths, pdf, png, trust_coverage_min, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df = io.load_tables(metrics_paths, "metrics")
    level = float(df["coverage_level"].iloc[0])
    # the trust limit first, so that it enters the figure's legend
    fig, axes = plotting.sweep_figure(df, "z_true_m", "true depth $Z$ [m]", [
        dict(y="coverage", yerr="coverage_se", ylabel=f"coverage ({100 * level:g} % ellipsoid)", ref=level,
             ref_label=f"nominal {level:g}"),
    ], aspect=0.62)
    axes[0].axhline(trust_coverage_min, color="0.4", lw=0.8, ls=":")
    axes[0].annotate(f"trust limit {trust_coverage_min:g}", (0.02, trust_coverage_min), xycoords=("axes fraction", "data"),
                     va="bottom", fontsize="small", color="0.3")
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png, snakemake.params.trust_coverage_min,
         page=snakemake.params.page,
         log_path=snakemake.log[0])
