"""Rule `realdata_dense`: the project's matcher in dense mode (every node of a stride grid) at each scale, with
each node's distance to the matcher's own depth edges.

No inputs (the pair as for `realdata_matches`). Output: results/realdata/dense.parquet (table `realdata_dense`).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.realdata.datasets import load_pair
from stereo_uq.realdata.dense import dense_match
from stereo_uq.realdata.matching import MatcherSettings


def main(out_path, realdata, log_path=None, run_config=None):
    log = setup_logging(log_path)
    pair = load_pair(realdata["dataset"])
    log.info("pair: %s", pair.describe())
    settings = MatcherSettings.from_config(realdata)
    df = dense_match(pair, realdata["scales"], settings, realdata["dense_stride_px"], realdata["search_margin_px"],
                     realdata["edge_jump_px"], log=log)
    io.write_table(df, out_path, "realdata_dense", io.provenance(run_config=run_config, params=realdata,
                                                                 pair=pair.describe()))
    log.info("wrote %s: %d nodes, %d accepted", out_path, len(df), int(df["accepted"].sum()))


if "snakemake" in globals():
    main(snakemake.output.dense, dict(snakemake.params.realdata), snakemake.log[0], run_config=snakemake.config)
