"""Figure `covariance_error_vs_depth`: depth standard-deviation ratio and relative covariance error vs depth.

Inputs: results/metrics/{rectified depth sweeps}.parquet. Outputs: report/figures/covariance_error_vs_depth.pdf/.png.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.report import plotting


def main(metrics_paths, pdf, png, page=None, log_path=None):
    log = setup_logging(log_path)
    plotting.use_style(page)
    df = io.load_tables(metrics_paths, "metrics")
    df = df[df["representation"] == "cartesian"]  # covariances in metres only
    fig, axes = plotting.sweep_figure(df, "z_true_m", "true depth $Z$ [m]", [
        dict(y="std_ratio_z", yerr="std_ratio_z_se", ylabel=r"$\sigma_Z$ method / $\sigma_Z$ MC", ref=1.0,
             ylim=(0.5, 1.1)),
        dict(y="cov_rel_frobenius", yerr="cov_rel_frobenius_se",
             ylabel=r"$\|\Sigma - \Sigma_{MC}\|_F / \|\Sigma_{MC}\|_F$", yscale="log", ylim=(1e-6, 1.0)),
    ])
    plotting.save_figure(fig, pdf, png)
    log.info("wrote %s and %s", pdf, png)


if "snakemake" in globals():
    main(list(snakemake.input.metrics), snakemake.output.pdf, snakemake.output.png, page=snakemake.params.page,
         log_path=snakemake.log[0])
