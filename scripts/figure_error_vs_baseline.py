"""Figure `error_vs_baseline`: KL divergence and coverage of each method vs the baseline.

Inputs: results/metrics/{baseline_m sweeps}.parquet. Outputs: report/figures/error_vs_baseline.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(metrics_paths, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df = io.load_tables(metrics_paths, "metrics")
    fig, _ = plotting.trust_criteria_figure(df, "baseline_m", "baseline $b$ [m]")
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
