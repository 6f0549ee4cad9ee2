# Run on a SLURM cluster through Snakemake's own executor plugin
# (snakemake-executor-plugin-slurm, pinned in environment.txt):
#
#   snakemake --workflow-profile workflow/profiles/slurm
#
# Cheap rules run on the submit host (`localrule: True`); each Monte Carlo
# shard and each metrics job is one cluster job. Resources below were sized from the
# rules' benchmark files on the full chapter config (1e7 samples/point, 2026-12-13):
# montecarlo_shard max_rss 160 MB, at most 10.6 s; metrics max_rss 253 MB, at most 42 s;
# with headroom for sweeps ten times larger. Add your site's settings, for example:
#   default-resources: {slurm_partition: "short", slurm_account: "myproject"}
# Without slurmdbd (no accounting) add `slurm-status-command: squeue`.
executor: slurm
jobs: 100
latency-wait: 60
retries: 1
rerun-incomplete: true
show-failed-logs: true
default-resources:
  mem_mb: 1000
  runtime: 15
set-threads:
  montecarlo_shard: 1
  metrics: 1
set-resources:
  montecarlo_shard:
    mem_mb: 500
    runtime: 20
  metrics:
    mem_mb: 2000  # 650 MB max_rss on the full config (2026-12-20): a fused scenario's job holds its samples' images
    runtime: 20
