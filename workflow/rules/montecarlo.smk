rule montecarlo_shard:
    input:
        unpack(noise_inputs),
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
        mc=mc_settings("groups"),
        shards=config["montecarlo"]["shards"],
        empirical_scale=lambda w: scenario_noise(w.scenario)["empirical_scale"],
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
    localrule: True
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        mc=mc_settings("noise", "calibration"),
        unstable_rel_se=config["metrics"]["unstable_rel_se"],
    script:
        "../../scripts/montecarlo_merge.py"
