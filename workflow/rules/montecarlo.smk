rule montecarlo_shard:
    input:
        scene="results/scenes/{scenario}.parquet",
    output:
        shard="results/montecarlo/{scenario}/shard-{shard}.parquet",
    log:
        "logs/montecarlo_shard/{scenario}/shard-{shard}.log",
    benchmark:
        "results/benchmarks/montecarlo_shard/{scenario}/shard-{shard}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=60,
    params:
        seed=config["seed"],
        samples=scenario_samples,
        block_size=config["montecarlo"]["block_size"],
        shards=config["montecarlo"]["shards"],
        d_min_px=config["estimand"]["d_min_px"],
        estimator=scenario_estimator,
        # fault injection for tests: True only for the chosen shard, so that clearing it
        # changes the params of that shard alone
        fail=lambda w: int(w.shard) == config["testing"]["fail_shard"],
    script:
        "../../scripts/montecarlo_shard.py"


rule montecarlo_merge:
    input:
        shards=mc_shards,
        scene="results/scenes/{scenario}.parquet",
    output:
        moments="results/montecarlo/{scenario}.parquet",
        groups="results/montecarlo/{scenario}/groups.parquet",
    log:
        "logs/montecarlo_merge/{scenario}.log",
    benchmark:
        "results/benchmarks/montecarlo_merge/{scenario}.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        samples=scenario_samples,
        block_size=config["montecarlo"]["block_size"],
        groups=config["montecarlo"]["groups"],
        unstable_rel_se=config["metrics"]["unstable_rel_se"],
        estimator=scenario_estimator,
        d_min_px=config["estimand"]["d_min_px"],
    script:
        "../../scripts/montecarlo_merge.py"
