"""Rule `propagate`: one propagator on every point of one scenario.

Input: results/scenes/{scenario}.parquet. Output:
results/propagated/{scenario}/{method}.parquet (table `propagated`: mean,
covariance, seconds per point).
"""

from stereo_uq import io
from stereo_uq.joblog import setup_logging
from stereo_uq.pipeline import propagate_scene


def main(scene_path, out_path, method, method_params, log_path=None, run_config=None):
    log = setup_logging(log_path)
    scene, _ = io.read_table(scene_path, "scene")
    df = propagate_scene(scene, method, dict(method_params))
    prov = io.provenance(run_config=run_config, params={"method": method, **method_params})
    io.write_table(df, out_path, "propagated", prov)
    log.info("%s on %d points: %.3g us per point", method, len(df), 1e6 * df["seconds_per_point"].mean())


if "snakemake" in globals():
    main(snakemake.input.scene, snakemake.output.propagated, snakemake.params.method,
         snakemake.params.method_params, snakemake.log[0], run_config=snakemake.config)
