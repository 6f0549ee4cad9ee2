"""Rule `calibration_share`: the share of var(Z) due to each calibration parameter against depth, for the
configured pixel noise and for a sub-pixel matcher's sigma (linearised; stereo_uq.propagation.calibrated).

Input: results/realdata/screening.parquet where the real-data rules run (the matcher's recommended,
screened sigma: the one `noise` prints).
Output: results/calibration/share.parquet (table `calibration_share`).
"""

import numpy as np

from stereo_uq.calibration.share import share_sweep
from stereo_uq.core.joblog import setup_logging
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.plan import matcher_sigma_px
from stereo_uq.propagation.calibrated import PARAMETERS


def main(out_path, study, rig, sigma_px, screening_path=None, log_path=None, run_config=None):
    log = setup_logging(log_path)
    matcher = matcher_sigma_px(study["matcher_sigma_px"], screening_path)
    rs = RectifiedStereo(rig["focal_px"], rig["baseline_m"], rig["cx"], rig["cy"])
    depths = np.geomspace(study["depth_min_m"], study["depth_max_m"], study["points"])
    sigmas = {k: study[k] for _, k, _ in PARAMETERS}
    df = share_sweep(rs, depths, {"configured": sigma_px, "matcher": matcher}, sigmas)
    io.write_table(df, out_path, "calibration_share", io.provenance(run_config=run_config, params=dict(
        study, matcher_sigma_px_used=matcher, matcher_sigma_from=(
        "the screened sigma of results/realdata/screening.parquet" if screening_path else "the config"))))
    log.info("wrote %s: pixel sigma %.3g px and matcher %.3g px", out_path, sigma_px, matcher)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.output.share, dict(p.study), dict(p.rig), p.sigma_px, snakemake.input.get("screening"),
         snakemake.log[0], run_config=snakemake.config)
