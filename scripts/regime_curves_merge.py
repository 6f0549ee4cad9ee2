"""Rule `regime_curves`: the curve sets of rule `regime_curves_part` as one table, keyed by noise_model and
corr_u, and the calibrated ones by yaw_ratio, scale_ratio, axis_offset, cx_ratio, baseline_share and input_dim (the
table advise and triangulate_with_uncertainty look their answers up in, once shipped).

Inputs: results/regime/curves/{part}.parquet, none where the curves shipped with stereo_uq were computed with
exactly these settings (they are copied then: the same numbers, without the hours). Output:
results/regime/curves.parquet (table `regime_curves`).
"""

import pandas as pd

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io


def main(part_paths, out_path, curves, seed, d_min_px, log_path=None, run_config=None, reused=False):
    log = setup_logging(log_path)
    params = dict(curves, seed=seed, d_min_px=d_min_px)
    if reused:
        from stereo_uq.trust.curves import SHIPPED, shipped_curves, shipped_settings_match

        if not shipped_settings_match(curves, seed, d_min_px):
            raise ValueError("regime_curves: the shipped curves were computed with other settings; recompute them")
        df = shipped_curves()[0]
        io.write_table(df, out_path, "regime_curves", io.provenance(run_config=run_config, params=params, curves=params,
                                                                    reused_from=str(SHIPPED)))
        log.info("wrote %s: the curves shipped with stereo_uq, computed with these settings (%d rows; "
                 "regime_curves.reuse_shipped: false recomputes them)", out_path, len(df))
        return
    parts = [io.read_table(p, "regime_curves")[0] for p in part_paths]
    df = pd.concat(parts, ignore_index=True)
    # a set: a noise model at one corr_u, or a calibrated set (input_dim > 4) at one yaw ratio and scale ratio
    keys = df.assign(calibrated=df["input_dim"] > 4)[["noise_model", "corr_u", "yaw_ratio", "scale_ratio", "axis_offset",
                                                      "cx_ratio", "baseline_share", "calibrated"]]
    keys = keys.drop_duplicates()
    if len(keys) != len(parts):
        raise ValueError(f"regime_curves: {len(parts)} parts hold {len(keys)} distinct curve sets")
    io.write_table(df, out_path, "regime_curves", io.provenance(run_config=run_config, params=params, curves=params))
    log.info("wrote %s: %d curve sets, %d rows", out_path, len(parts), len(df))


if "snakemake" in globals():
    p = snakemake.params
    main(list(snakemake.input.get("parts", [])), snakemake.output.curves, dict(p.curves), p.seed, p.d_min_px,
         snakemake.log[0], run_config=snakemake.config, reused=p.reused)
