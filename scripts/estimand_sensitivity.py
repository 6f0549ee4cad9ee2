"""Rule `estimand_sensitivity`: how the trust thresholds move with the estimand's d_min.

No inputs (a quick on-axis sweep on the configured rig, :func:`stereo_uq.trust.sweeps.sweep`, for each
d_min). Output: results/regime/estimand_sensitivity.parquet (table `estimand_sensitivity`).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.trust.sweeps import estimand_sensitivity


def main(out_path, d_min_px, samples, seed, limits, rig, methods, level, log_path=None, run_config=None):
    log = setup_logging(log_path)
    df = estimand_sensitivity(d_min_px, samples, seed, limits, methods, level, **rig)
    io.write_table(df, out_path, "estimand_sensitivity",
                   io.provenance(run_config=run_config, params={"d_min_px": d_min_px, "samples": samples, "seed": seed,
                                                                "limits": limits, "rig": rig}))
    for r in df[df["criterion"] == "verdict"].itertuples():
        log.info("d_min %g px: %s trusted to d/sigma_d %.3g [%.3g, %.3g] (%s)", r.d_min_px, r.method, r.threshold,
                 r.threshold_low, r.threshold_high, r.status)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.output.sensitivity, list(p.d_min_px), p.samples, p.seed, dict(p.limits), dict(p.rig),
         list(p.methods), p.level, snakemake.log[0], run_config=snakemake.config)
