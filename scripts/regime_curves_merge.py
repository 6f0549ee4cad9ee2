"""Rule `regime_curves`: the curve sets of rule `regime_curves_part` as one table, keyed by noise_model and
corr_u (the table advise and triangulate_with_uncertainty look their answers up in, once shipped).

Inputs: results/regime/curves/{part}.parquet. Output: results/regime/curves.parquet (table `regime_curves`).
"""

import pandas as pd

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io


def main(part_paths, out_path, curves, seed, d_min_px, log_path=None, run_config=None):
    log = setup_logging(log_path)
    parts = [io.read_table(p, "regime_curves")[0] for p in part_paths]
    df = pd.concat(parts, ignore_index=True)
    keys = df[["noise_model", "corr_u"]].drop_duplicates()
    if len(keys) != len(parts):
        raise ValueError(f"regime_curves: {len(parts)} parts hold {len(keys)} distinct curve sets")
    params = dict(curves, seed=seed, d_min_px=d_min_px)
    io.write_table(df, out_path, "regime_curves", io.provenance(run_config=run_config, params=params, curves=params))
    log.info("wrote %s: %d curve sets, %d rows", out_path, len(parts), len(df))


if "snakemake" in globals():
    p = snakemake.params
    main(list(snakemake.input.parts), snakemake.output.curves, dict(p.curves), p.seed, p.d_min_px, snakemake.log[0],
         run_config=snakemake.config)
