# Local defaults, used automatically by `snakemake` from the project root.
rerun-incomplete: true
show-failed-logs: true
printshellcmds: false
latency-wait: 5
default-resources:
  mem_mb: 1000
  runtime: 10
# The greedy scheduler picks the ready jobs by priority at once; the default ILP solves a small program at
# each pick, about 2.5 s of the CI config's minute on 2 cores (issue 29)
scheduler: greedy
