"""Rule `realdata_coverage`: the coverage of each method's 95 % depth interval on the real matches, for
each sigma choice (robust, std, calibrated, and the synthetic-Gaussian control).

Input: results/realdata/matches.parquet. Output: results/realdata/coverage.parquet (table
`realdata_coverage`).
"""

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.realdata.datasets import load_pair
from stereo_uq.realdata.stages import coverage_table


def main(matches_path, out_path, realdata, seed, level, ut, log_path=None, run_config=None):
    log = setup_logging(log_path)
    matches, _ = io.read_table(matches_path, "realdata_matches")
    pair = load_pair(realdata["dataset"])
    df = coverage_table(matches, pair, seed, level, mc_samples=realdata["mc_samples"], ut=dict(ut),
                        control_seeds=realdata["control_seeds"])
    io.write_table(df, out_path, "realdata_coverage", io.provenance(run_config=run_config, params=dict(
        realdata, seed=seed, level=level), seed=seed))
    for r in df.itertuples():
        log.info("scale %d, %s sigma (%.3g px), %s: coverage %.3f +- %.3f of %d (%d seeds)", r.scale, r.sigma_choice,
                 r.sigma_d_px, r.method, r.coverage, r.coverage_se, r.matches, r.seeds)


if "snakemake" in globals():
    p = snakemake.params
    main(snakemake.input.matches, snakemake.output.coverage, dict(p.realdata), p.seed, p.level, dict(p.ut),
         snakemake.log[0], run_config=snakemake.config)
