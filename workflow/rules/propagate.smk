# One job per scenario runs every enabled method (each file as before: results/propagated/{scenario}/{method}.parquet):
# the work per method is small, so one process start-up serves them all.
rule propagate:
    input:
        unpack(noise_inputs),
        scene="results/scenes/{scenario}.parquet",
    output:
        **{m: f"results/propagated/{{scenario}}/{m}.parquet" for m in METHODS},
    log:
        "logs/propagate/{scenario}.log",
    benchmark:
        "results/benchmarks/propagate/{scenario}.tsv"
    localrule: True
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        method_params={m: method_params(SimpleNamespace(method=m)) for m in METHODS},
        noise=lambda w: scenario_noise(w.scenario),
        calibration=lambda w: scenario_calibration(w.scenario),
    script:
        "../../scripts/propagate.py"
