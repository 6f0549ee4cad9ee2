"""Rule `regime`: trust thresholds in d / sigma_d per method and criterion, from the rectified depth sweeps.

Inputs: results/metrics/{depth sweeps}.parquet. Output: results/regime/thresholds.parquet
(table `regime`: method, criterion, threshold d/sigma_d with its interval, and the
depths they correspond to on the configured rig).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.evaluation.thresholds import regime_table
from stereo_uq.pipeline import store as io


def main(metrics_paths, out_path, limits, rig, log_path=None, run_config=None):
    log = setup_logging(log_path)
    df = regime_table(io.load_tables(metrics_paths, "metrics"), limits, **rig)
    io.write_table(df, out_path, "regime", io.provenance(run_config=run_config, params={"limits": limits, "rig": rig}))
    for r in df.itertuples():
        log.info("%s %s: d/sigma_d* = %.3g [%.3g, %.3g] (%s)", r.method, r.criterion, r.threshold,
                 r.threshold_low, r.threshold_high, r.status)


if "snakemake" in globals():
    p = snakemake.params
    main(list(snakemake.input.metrics), snakemake.output.thresholds, dict(p.limits), dict(p.rig), snakemake.log[0],
         run_config=snakemake.config)
