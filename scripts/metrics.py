"""Rule `metrics`: every metric per point x method against Monte Carlo, with MC uncertainty.

Inputs: the scene, the merged MC moments and groups, the propagated tables.
Output: results/metrics/{scenario}.parquet (table `metrics`).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import monte_carlo_settings
from stereo_uq.pipeline.stages import scene_metrics


def main(scene_path, moments_path, groups_path, propagated_paths, out_path, mc, coverage_samples, coverage_level,
         log_path=None, run_config=None, errors_path=None, empirical_scale=1):
    log = setup_logging(log_path)
    scene, _ = io.read_table(scene_path, "scene")
    moments, _ = io.read_table(moments_path, "montecarlo")
    groups, _ = io.read_table(groups_path, "mc_groups")
    prop = [io.read_table(p, "propagated")[0] for p in propagated_paths]
    settings = monte_carlo_settings(mc, errors_path, empirical_scale)
    df = scene_metrics(scene, moments, groups, prop, settings, coverage_samples, coverage_level)
    params = dict(settings.as_dict(), coverage_samples=coverage_samples, coverage_level=coverage_level)
    io.write_table(df, out_path, "metrics", io.provenance(run_config=run_config, params=params))
    for (method, variant), g in df.groupby(["method", "variant"]):
        log.info("%s/%s: median KL(MC||method) %.3g nats, min coverage %.3f", method, variant,
                 g["kl_mc_method_nats"].median(), g["coverage"].min())


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.scene, snakemake.input.moments, snakemake.input.groups, list(snakemake.input.propagated),
         snakemake.output.metrics, dict(p.mc), p.coverage_samples, p.coverage_level, snakemake.log[0],
         run_config=snakemake.config, errors_path=snakemake.input.get("errors"), empirical_scale=p.empirical_scale)
