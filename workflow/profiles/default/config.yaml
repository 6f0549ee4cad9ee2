# Local defaults, used automatically by `snakemake` from the project root.
rerun-incomplete: true
show-failed-logs: true
printshellcmds: false
latency-wait: 5
default-resources:
  mem_mb: 1000
  runtime: 10
