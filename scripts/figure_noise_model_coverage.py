"""Figure `noise_model_coverage`: the coverage of each method's ellipsoid on the depth sweep under each
pixel noise model (one panel per model), against the true depth (the same points in every panel).

Inputs: results/metrics/{rectified depth sweeps, every noise model}.parquet, with the models' names.
Outputs: report/figures/noise_model_coverage.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(metrics_paths, models, pdf, png, trust_coverage_min, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    frames = [io.read_table(p, "metrics")[0] for p in metrics_paths]
    ncols = min(2, len(frames))
    nrows = -(-len(frames) // ncols)
    fig, axes = plotting.subplots(nrows, ncols, aspect=0.36 * nrows, sharex=True, sharey=True, squeeze=False)
    for ax, df, name in zip(axes.flat, frames, models):
        level = float(df["coverage_level"].iloc[0])
        plotting.method_series(ax, df, "z_true_m", "coverage", "coverage_se", ylim=(0.5, 1.0))
        ax.axhline(level, color="k", lw=0.8, ls=(0, (4, 2)), label=f"nominal {level:g}")
        ax.axhline(trust_coverage_min, color="0.4", lw=0.8, ls=":", label=f"trust limit {trust_coverage_min:g}")
        ax.set_xscale("log")
        ax.set_title(name, fontsize="small")
    for ax in axes.flat[len(frames):]:
        ax.set_visible(False)
    for ax in axes[-1]:
        ax.set_xlabel("true depth $Z$ [m]")
    for ax in axes[:, 0]:
        ax.set_ylabel("coverage")
    axes[0, 0].set_ylim(0.5, 1.0)
    plotting.legend_below(fig, ncol=4)
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s (%s)", pdf, png, ", ".join(models))


if "snakemake" in globals():
    main(list(snakemake.input.metrics), list(snakemake.params.models), snakemake.output.pdf, snakemake.output.png,
         snakemake.params.trust_coverage_min, page=snakemake.params.page, log_path=snakemake.log[0])
