"""Rule `montecarlo_merge`: merge a scenario's shards exactly, in block order.

Inputs: results/montecarlo/{scenario}/shard-*.parquet. Outputs:
results/montecarlo/{scenario}.parquet (table `montecarlo`: mean, covariance,
standard errors, samples used and rejected, instability flag) and
results/montecarlo/{scenario}/groups.parquet (table `mc_groups`: jackknife groups).
"""

from stereo_uq import io
from stereo_uq.pipeline import mc_merge, setup_logging


def main(shard_paths, moments_path, groups_path, samples, block_size, groups, unstable_rel_se, log_path=None):
    log = setup_logging(log_path)
    shards = [io.read_table(p, "mc_shard")[0] for p in shard_paths]
    moments, grp = mc_merge(shards, samples, block_size, groups, unstable_rel_se)
    params = dict(samples=samples, block_size=block_size, groups=groups, unstable_rel_se=unstable_rel_se)
    io.write_table(grp, groups_path, "mc_groups", io.provenance(params))
    io.write_table(moments, moments_path, "montecarlo", io.provenance(params))
    log.info("merged %d shards: %d points, %d flagged unstable, max rejected fraction %.3g",
             len(shards), len(moments), int(moments["moments_unstable"].sum()), moments["rejected_fraction"].max())


if "snakemake" in globals():
    p = snakemake.params
    main(list(snakemake.input.shards), snakemake.output.moments, snakemake.output.groups, p.samples,
         p.block_size, p.groups, p.unstable_rel_se, snakemake.log[0])
