# Run on a SLURM cluster through Snakemake's own executor plugin
# (snakemake-executor-plugin-slurm, pinned in environment.txt):
#
#   snakemake --workflow-profile workflow/profiles/slurm
#
# Cheap rules run on the submit host (localrules in the Snakefile); each Monte Carlo
# shard and each metrics job is one cluster job. Resources below were sized from the
# rules' benchmark files (max_rss, s) on the full chapter config with headroom
# (benchmarks/README.md). Add your site's settings, for example:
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
    mem_mb: 800
    runtime: 30
  metrics:
    mem_mb: 1500
    runtime: 30
