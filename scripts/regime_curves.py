"""Rule `regime_curves`: coverage (at every tabulated level) and the exact Hellinger distance of each method
against d/sigma_d on on-axis points, dense where the criteria cross their limits.

No inputs. Output: results/regime/curves.parquet (table `regime_curves`).
"""

import numpy as np

from stereo_uq import io
from stereo_uq.curves import measure_curves
from stereo_uq.joblog import setup_logging


def ratios_of(curves: dict) -> np.ndarray:
    """The d/sigma_d of the curves: log-spaced over the range, and denser in each dense range."""
    r = [np.geomspace(curves["ratio_max"], curves["ratio_min"], curves["points"])]
    r += [np.geomspace(hi, lo, curves["dense_points"] + 2)[1:-1] for lo, hi in curves["dense"]]
    return np.unique(np.concatenate(r))[::-1]


def main(out_path, curves, seed, d_min_px, log_path=None, run_config=None):
    log = setup_logging(log_path)
    ratios = ratios_of(curves)
    log.info("%d points from d/sigma_d = %g to %g, %d samples each", ratios.size, ratios.min(), ratios.max(),
             curves["samples"])
    df = measure_curves(ratios, curves["samples"], seed, d_min_px=d_min_px)
    params = dict(curves, seed=seed, d_min_px=d_min_px)
    io.write_table(df, out_path, "regime_curves", io.provenance(run_config=run_config, params=params, curves=params))
    log.info("wrote %s (%d rows)", out_path, len(df))


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.output.curves, dict(p.curves), p.seed, p.d_min_px, snakemake.log[0], run_config=snakemake.config)
