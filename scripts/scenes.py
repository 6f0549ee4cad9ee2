"""Rule `scenes`: build one scenario's scene table.

Inputs: none (config only). Output: results/scenes/{scenario}.parquet
(table `scene`: points, true 3D, clean pixels, d, d / sigma_d).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.scenes import build_scene


def main(name, config, seed, out_path, log_path=None, run_config=None):
    log = setup_logging(log_path)
    cfg = dict(config, scenarios={name: config["scenario"]})
    scene = build_scene(name, cfg)
    prov = io.provenance(run_config=run_config, params={"seed": seed, **config}, scenario=name)
    io.write_table(scene, out_path, "scene", prov)
    log.info("scenario %s: %d points, d/sigma_d from %.3g to %.3g -> %s", name, len(scene),
             scene["d_over_sigma_d"].max(), scene["d_over_sigma_d"].min(), out_path)


if "snakemake" in globals():
    main(snakemake.params.name, snakemake.params.config, snakemake.params.seed,
         snakemake.output.scene, snakemake.log[0], run_config=snakemake.config)
