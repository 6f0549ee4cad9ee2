rule scenes:
    output:
        scene="results/scenes/{scenario}.parquet",
    log:
        "logs/scenes/{scenario}.log",
    benchmark:
        "results/benchmarks/scenes/{scenario}.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        name=lambda w: w.scenario,
        config=scenario_config,
        seed=config["seed"],
    script:
        "../../scripts/scenes.py"
