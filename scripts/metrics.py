"""Rule `metrics`: every metric per point x method against Monte Carlo, with MC uncertainty.

Inputs: the scene, the merged MC moments and groups, the propagated tables.
Output: results/metrics/{scenario}.parquet (table `metrics`).

The rule's job first runs the two steps before this one in the same process (issue 29: one start-up, not
three): ``montecarlo_merge.main`` (the shards -> the moments and groups) and ``propagate.main`` (the scene ->
every method's file), each with its own log.
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import monte_carlo_settings
from stereo_uq.pipeline.stages import mc_shard, scene_metrics


def main(scene_path, moments_path, groups_path, propagated_paths, out_path, mc, coverage_samples, coverage_level,
         log_path=None, run_config=None, errors_path=None, empirical_scale=1, triangulated=None):
    log = setup_logging(log_path)
    scene, _ = io.read_table(scene_path, "scene")
    moments, _ = io.read_table(moments_path, "montecarlo")
    groups, _ = io.read_table(groups_path, "mc_groups")
    prop = [io.read_table(p, "propagated")[0] for p in propagated_paths]
    settings = monte_carlo_settings(mc, errors_path, empirical_scale)
    df = scene_metrics(scene, moments, groups, prop, settings, coverage_samples, coverage_level,
                       triangulated=triangulated)
    params = dict(settings.as_dict(), coverage_samples=coverage_samples, coverage_level=coverage_level)
    io.write_table(df, out_path, "metrics", io.provenance(run_config=run_config, params=params))
    for (method, variant), g in df.groupby(["method", "variant"]):
        log.info("%s/%s: median KL(MC||method) %.3g nats, min coverage %.3f", method, variant,
                 g["kl_mc_method_nats"].median(), g["coverage"].min())


if "snakemake" in globals():
    import montecarlo_merge  # the rule's scripts folder is on the path
    import propagate

    p = snakemake.params
    errors = snakemake.input.get("errors")
    drawn, kept = None, None
    if p.fused:  # the diagnostics judge every block: draw them once, here (the shards drew none)
        kept = {}
        setup_logging(snakemake.log.montecarlo_merge).info(
            "drawing all %d samples a point here, for the moments and the diagnostics", dict(p.mc)["samples"])
        settings = monte_carlo_settings(dict(p.mc, estimator="plain"), errors, p.empirical_scale)
        drawn = mc_shard(io.read_table(snakemake.input.scene, "scene")[0], settings, 1, 0, keep=kept)
    montecarlo_merge.main(list(snakemake.input.shards), snakemake.input.scene, snakemake.output.moments,
                          snakemake.output.groups, dict(p.merge_mc), p.unstable_rel_se, snakemake.log.montecarlo_merge,
                          run_config=snakemake.config, drawn=drawn)
    prop = {m: snakemake.output[m] for m in p.methods}
    propagate.main(snakemake.input.scene, prop, {k: dict(v) for k, v in p.method_params.items()}, dict(p.noise), errors,
                   snakemake.log.propagate, run_config=snakemake.config, calibration=dict(p.calibration))
    main(snakemake.input.scene, snakemake.output.moments, snakemake.output.groups, list(prop.values()),
         snakemake.output.metrics, dict(p.mc), p.coverage_samples, p.coverage_level, snakemake.log.metrics,
         run_config=snakemake.config, errors_path=errors, empirical_scale=p.empirical_scale, triangulated=kept)
