"""Rule `realdata_matches`: match the real pair at each scale and compare with its ground truth.

No inputs (the pair ships with scikit-image, or realdata.dataset names a Middlebury folder).
Output: results/realdata/matches.parquet (table `realdata_matches`: every candidate feature).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.realdata.datasets import load_pair
from stereo_uq.realdata.matching import MatcherSettings
from stereo_uq.realdata.stages import match_pair


def main(out_path, realdata, log_path=None, run_config=None):
    log = setup_logging(log_path)
    pair = load_pair(realdata["dataset"])
    log.info("pair: %s", pair.describe())
    settings = MatcherSettings.from_config(realdata)
    df = match_pair(pair, realdata["scales"], settings, realdata["occlusion_jump_px"], realdata["search_margin_px"],
                    log=log)
    io.write_table(df, out_path, "realdata_matches", io.provenance(run_config=run_config, params=realdata,
                                                                   pair=pair.describe()))
    log.info("wrote %s: %d candidates, %d accepted", out_path, len(df), int(df["accepted"].sum()))


if "snakemake" in globals():
    main(snakemake.output.matches, dict(snakemake.params.realdata), snakemake.log[0], run_config=snakemake.config)
