rule metrics:
    input:
        scene="results/scenes/{scenario}.parquet",
        moments="results/montecarlo/{scenario}.parquet",
        groups="results/montecarlo/{scenario}/groups.parquet",
        propagated=propagated,
    output:
        metrics="results/metrics/{scenario}.parquet",
    log:
        "logs/metrics/{scenario}.log",
    benchmark:
        "results/benchmarks/metrics/{scenario}.tsv"
    threads: 1
    resources:
        mem_mb=2000,
        runtime=20,
    params:
        seed=config["seed"],
        samples=config["montecarlo"]["samples"],
        block_size=config["montecarlo"]["block_size"],
        coverage_samples=config["metrics"]["coverage_samples"],
        coverage_level=config["metrics"]["coverage_level"],
    script:
        "../../scripts/metrics.py"


rule data:
    input:
        data_targets(),
