"""Rule `ut_parameters`: the UT over a grid of (alpha, beta, kappa) on one depth sweep, against MC.

Inputs: the scene, MC moments and groups. Output: results/ut_parameters/{scenario}.parquet
(table `ut_parameters`: point x combination, moment metrics with jackknife s.e.).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.stages import ut_parameter_study


def main(scene_path, moments_path, groups_path, out_path, alpha, beta, kappa, log_path=None, run_config=None):
    log = setup_logging(log_path)
    scene, _ = io.read_table(scene_path, "scene")
    moments, _ = io.read_table(moments_path, "montecarlo")
    groups, _ = io.read_table(groups_path, "mc_groups")
    df = ut_parameter_study(scene, moments, groups, alpha, beta, kappa)
    prov = io.provenance(run_config=run_config, params={"alpha": alpha, "beta": beta, "kappa": kappa})
    io.write_table(df, out_path, "ut_parameters", prov)
    log.info("%d UT parameter combinations on %d points", len(alpha) * len(beta) * len(kappa), len(scene))


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.scene, snakemake.input.moments, snakemake.input.groups, snakemake.output.study,
         p.alpha, p.beta, p.kappa, snakemake.log[0], run_config=snakemake.config)
