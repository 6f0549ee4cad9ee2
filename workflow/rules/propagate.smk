rule propagate:
    input:
        unpack(noise_inputs),
        scene="results/scenes/{scenario}.parquet",
    output:
        propagated="results/propagated/{scenario}/{method}.parquet",
    log:
        "logs/propagate/{scenario}/{method}.log",
    benchmark:
        "results/benchmarks/propagate/{scenario}/{method}.tsv"
    localrule: True
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        method=lambda w: w.method,
        method_params=method_params,
        noise=lambda w: scenario_noise(w.scenario),
        calibration=lambda w: scenario_calibration(w.scenario),
    script:
        "../../scripts/propagate.py"
