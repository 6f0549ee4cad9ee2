"""Step 1 of rule `metrics`: merge a scenario's shards exactly, in block order.

Inputs: results/montecarlo/{scenario}/shard-*.parquet and the scene (for the control variate's
Taylor moments). Outputs:
results/montecarlo/{scenario}.parquet (table `montecarlo`: mean, covariance,
standard errors, samples used and rejected, instability flag) and
results/montecarlo/{scenario}/groups.parquet (table `mc_groups`: jackknife groups).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.groundtruth.settings import MonteCarloSettings
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.stages import mc_merge, shard_table


def main(shard_paths, scene_path, moments_path, groups_path, mc, unstable_rel_se, log_path=None, run_config=None,
         drawn=None):
    """``drawn``: the blocks the metrics job drew itself (a shard table), merged with the shards'."""
    log = setup_logging(log_path)
    settings = MonteCarloSettings.from_dict(mc)
    shards = [io.read_table(p, shard_table(settings.estimator))[0] for p in shard_paths]
    if drawn is not None:
        shards.append(drawn)
    scene, _ = io.read_table(scene_path, "scene")
    moments, grp = mc_merge(shards, scene, settings, unstable_rel_se)
    params = dict(mc, unstable_rel_se=unstable_rel_se)
    io.write_table(grp, groups_path, "mc_groups", io.provenance(run_config=run_config, params=params))
    io.write_table(moments, moments_path, "montecarlo", io.provenance(run_config=run_config, params=params))
    log.info("merged %d shards: %d points, %d flagged unstable, max rejected fraction %.3g",
             len(shards), len(moments), int(moments["moments_unstable"].sum()), moments["rejected_fraction"].max())
    for r in moments.itertuples():
        log.info("point %d: %s estimator, variance reduction %.3g (var Z), %.3g (mean Z)", r.point_id, r.estimator,
                 r.variance_reduction_var_z, r.variance_reduction_mean_z)

