"""Rule `calibration_rigs`: one rig's systematic error. Rigs drawn from the calibration study's sigmas, each
shared by every point it triangulates; per rig and depth the systematic depth error and the conditional
coverage of the pixel-noise-only and the ensemble 95 % regions (stereo_uq.calibration.rigs).

Input: results/realdata/screening.parquet where the real-data rules run (the matcher's recommended,
screened sigma: the one `noise` prints).
Output: results/calibration/rigs.parquet (table `calibration_rigs`).
"""

import numpy as np

from stereo_uq.calibration.rigs import rig_study
from stereo_uq.core.joblog import setup_logging
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import matcher_sigma_px
from stereo_uq.propagation.calibrated import PARAMETERS


def main(out_path, study, rig, sigma_px, seed, level, d_min_px, screening_path=None, log_path=None, run_config=None):
    log = setup_logging(log_path)
    matcher = matcher_sigma_px(study["matcher_sigma_px"], screening_path)
    rs = RectifiedStereo(rig["focal_px"], rig["baseline_m"], rig["cx"], rig["cy"])
    sigmas = {k: study[k] for _, k, _ in PARAMETERS}
    depths = np.asarray(study["rig_depths_m"], dtype=float)
    log.info("%d rigs x %d depths x %d samples, pixel sigma %.3g px and matcher %.3g px (%s)", study["rigs"],
             depths.size, study["rig_samples"], sigma_px, matcher,
             "the screened sigma of the real matches" if screening_path else "calibration_study.matcher_sigma_px")
    df = rig_study(rs, depths, {"configured": sigma_px, "matcher": matcher}, sigmas, study["rigs"],
                   study["rig_samples"], scenario_seed(seed, "calibration_rigs"), level, d_min_px)
    io.write_table(df, out_path, "calibration_rigs", io.provenance(run_config=run_config, params=dict(
        study, matcher_sigma_px_used=matcher, seed=seed, level=level, d_min_px=d_min_px, matcher_sigma_from=(
            "the screened sigma of results/realdata/screening.parquet" if screening_path else "the config"))))
    log.info("wrote %s (%d rows)", out_path, len(df))


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.output.rigs, dict(p.study), dict(p.rig), p.sigma_px, p.seed, p.level, p.d_min_px,
         snakemake.input.get("screening"), snakemake.log[0], run_config=snakemake.config)
