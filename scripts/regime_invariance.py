"""Rule `regime_invariance`: how far the trust thresholds move with each quantity the shipped curves ignore
(the vL-vR correlation, anisotropic noise, d_min / sigma_d) or tabulate (corr_u, the noise models), against
the Monte Carlo floor (the same curves from another seed); stereo_uq.trust.curve_study.invariance_table.

Input: results/regime/curves.parquet. Output: results/regime/invariance.parquet (table `regime_invariance`).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import curve_ratios
from stereo_uq.trust.curve_study import invariance_table


def main(curves_path, out_path, curves, seed, d_min_px, log_path=None, run_config=None):
    log = setup_logging(log_path)
    table, _ = io.read_table(curves_path, "regime_curves")
    ratios = curve_ratios(curves)
    log.info("%d points, %d samples each", ratios.size, curves["invariance_samples"])
    df = invariance_table(table, ratios, curves["invariance_samples"], seed, d_min_px)
    params = dict(curves, seed=seed, d_min_px=d_min_px)
    io.write_table(df, out_path, "regime_invariance", io.provenance(run_config=run_config, params=params))
    for q, g in df.groupby("quantity", sort=False):
        log.info("%s: largest threshold shift %.3g (Monte Carlo half-interval up to %.3g)", q,
                 g["shift_rel"].abs().max(), g["interval_rel"].max())


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.curves, snakemake.output.invariance, dict(p.curves), p.seed, p.d_min_px, snakemake.log[0],
         run_config=snakemake.config)
