"""Rule `montecarlo_shard`: the Monte Carlo blocks of one shard of one scenario.

Input: results/scenes/{scenario}.parquet. Output:
results/montecarlo/{scenario}/shard-{shard}.parquet (table `mc_shard`: per
point and block, count, rejected, mean and M2 - exactly mergeable), on the declared
estimand d > d_min_px (samples outside it are rejected and counted). Where the scenario's diagnostics judge
all of its blocks (``fused``: plan.fused_diagnostics) the shard draws none and the metrics job draws them.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import monte_carlo_settings
from stereo_uq.pipeline.montecarlo_stage import mc_shard, shard_table


def main(scene_path, out_path, shard, shards, mc, log_path=None, run_config=None, errors_path=None,
         empirical_scale=1, fused=False):
    log = setup_logging(log_path)
    settings = monte_carlo_settings(mc, errors_path, empirical_scale)
    scene, _ = io.read_table(scene_path, "scene")
    log.info("scenario %s shard %d/%d: %d points x %d samples (block %d), estimand d > %g px, %s estimator, %s noise, "
             "calibration uncertainty: %s", scene["scenario"].iloc[0], shard, shards, len(scene), settings.samples,
             settings.block_size, settings.d_min_px, settings.estimator, settings.noise.describe(),
             settings.calibration.describe())
    if fused:  # the metrics job draws every block once, for the moments and the diagnostics
        log.info("scenario %s: its diagnostics judge every block, so the metrics job draws them (no blocks here)",
                 scene["scenario"].iloc[0])
    df = mc_shard(scene, settings, shards, shard, blocks=[] if fused else None)
    params = dict(settings.as_dict(), shards=shards, shard=shard)
    io.write_table(df, out_path, shard_table(settings.estimator),
                   io.provenance(run_config=run_config, params=params, **params))
    log.info("wrote %s (%d rows)", out_path, len(df))


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.scene, snakemake.output.shard, int(snakemake.wildcards.shard), p.shards, dict(p.mc),
         snakemake.log[0], run_config=snakemake.config, errors_path=snakemake.input.get("errors"),
         empirical_scale=p.empirical_scale, fused=p.fused)
