"""Rule `regime`: trust thresholds in d / sigma_d per method, from the rectified depth sweeps.

Inputs: results/metrics/{depth sweeps}.parquet. Output: results/regime/thresholds.parquet
(table `regime`: method, criterion, threshold d/sigma_d with its MC interval, and the
depths they correspond to on the configured rig).
"""

import numpy as np

from stereo_uq import io, plotting
from stereo_uq.pipeline import setup_logging
from stereo_uq.regime import trust_thresholds


def main(metrics_paths, out_path, coverage_min, kl_max, focal_px, baseline_m, sigma_px, log_path=None):
    log = setup_logging(log_path)
    m = plotting.load_tables(metrics_paths, "metrics")
    m = m[m["geometry"] == "rectified"]
    df = trust_thresholds(m, coverage_min, kl_max)
    sd = np.sqrt(2) * sigma_px
    for c in ("threshold", "threshold_low", "threshold_high"):
        df[c.replace("threshold", "depth") + "_m"] = focal_px * baseline_m / (df[c] * sd)
    io.write_table(df, out_path, "regime", io.provenance({"coverage_min": coverage_min, "kl_max": kl_max}))
    for r in df.itertuples():
        log.info("%s %s: d/sigma_d* = %.3g [%.3g, %.3g] (%s)", r.method, r.criterion, r.threshold,
                 r.threshold_low, r.threshold_high, r.status)


if "snakemake" in globals():
    p = snakemake.params
    main(list(snakemake.input.metrics), snakemake.output.thresholds, p.coverage_min, p.kl_max, p.focal_px,
         p.baseline_m, p.sigma_px, snakemake.log[0])
