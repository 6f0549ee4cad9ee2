"""Step 2 of rule `metrics`: every enabled method on every point of one scenario, one file per method.

Input: results/scenes/{scenario}.parquet (and the real matches for an empirical noise model). Outputs:
results/propagated/{scenario}/{method}.parquet for each method (table `propagated`: mean, covariance,
where each method is defined; no timing: the runtime table is the benchmark).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import scene_noise
from stereo_uq.pipeline.scenes import scene_inputs
from stereo_uq.pipeline.stages import propagate_scene
from stereo_uq.propagation.calibrated import CalibrationSigmas


def main(scene_path, out_paths: dict, method_params: dict, noise=None, errors_path=None, log_path=None,
         run_config=None, calibration=None):
    """``out_paths``: method -> output file; ``method_params``: method -> its parameters."""
    log = setup_logging(log_path)
    scene, _ = io.read_table(scene_path, "scene")
    model = scene_noise(noise, errors_path, (noise or {}).get("empirical_scale", 1))
    if not model.is_gaussian:
        log.info("pixel noise %s: the propagators get its %s", model.describe(),
                 model.propagation_covariance(scene_inputs(scene)[2][:1])[1])
    cal = CalibrationSigmas.from_mapping(calibration)
    if cal.any:
        log.info("calibration uncertainty (%s): every method on the augmented input, n = %d", cal.describe(),
                 4 + len(cal.active))
    for method, out_path in out_paths.items():
        params = dict(method_params.get(method, {}))
        df = propagate_scene(scene, method, params, noise=model, calibration=cal)
        prov = io.provenance(run_config=run_config, params={"method": method, **params, "noise": model.describe(),
                                                            "calibration": cal.as_dict()})
        io.write_table(df, out_path, "propagated", prov)
        log.info("%s on %d points: %d defined", method, len(df), int(df["valid"].sum()))

