# One rule per figure (rule figure_NAME <-> scripts/figure_NAME.py <-> report/figures/NAME.pdf|png),
# and one per table. They read only results/, so `snakemake figures` never reruns Monte Carlo.


for _name, (_inputs, _params, _category) in FIGURES.items():

    rule:
        name:
            f"figure_{_name}"
        input:
            **_inputs,
        output:
            pdf=f"report/figures/{_name}.pdf",
            png=report(
                f"report/figures/{_name}.png",
                caption=f"../report/{_name}.rst",
                category=_category,
                labels={"figure": _name},
            ),
        log:
            f"logs/figures/{_name}.log",
        benchmark:
            f"results/benchmarks/figures/{_name}.tsv"
        threads: 1
        resources:
            mem_mb=1000,
            runtime=5,
        params:
            **_params,
            figure=_name,  # bound now; `script:` is resolved per job, after the loop has moved on
            page=PAGE,
        script:
            "../../scripts/figure_{params.figure}.py"


rule table_setup:
    output:
        csv="report/tables/setup.csv",
        tex="report/tables/setup.tex",
        html=report(
            "report/tables/setup.html",
            caption="../report/table_setup.rst",
            category="7 Tables",
            labels={"table": "setup"},
        ),
    log:
        "logs/tables/setup.log",
    benchmark:
        "results/benchmarks/tables/setup.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        config=canonical({k: v for k, v in config.items() if k != "testing"}),
    script:
        "../../scripts/table_setup.py"


rule table_accuracy_summary:
    input:
        metrics=regime_inputs(),
    output:
        csv="report/tables/accuracy_summary.csv",
        tex="report/tables/accuracy_summary.tex",
        html=report(
            "report/tables/accuracy_summary.html",
            caption="../report/table_accuracy_summary.rst",
            category="7 Tables",
            labels={"table": "accuracy_summary"},
        ),
    log:
        "logs/tables/accuracy_summary.log",
    benchmark:
        "results/benchmarks/tables/accuracy_summary.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        provenance=canonical({"metrics": config["metrics"], "montecarlo": config["montecarlo"], "seed": config["seed"]}),
    script:
        "../../scripts/table_accuracy_summary.py"


rule table_regime_map:
    input:
        thresholds="results/regime/thresholds.parquet",
    output:
        csv="report/tables/regime_map.csv",
        tex="report/tables/regime_map.tex",
        html=report(
            "report/tables/regime_map.html",
            caption="../report/table_regime_map.rst",
            category="7 Tables",
            labels={"table": "regime_map"},
        ),
    log:
        "logs/tables/regime_map.log",
    benchmark:
        "results/benchmarks/tables/regime_map.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    script:
        "../../scripts/table_regime_map.py"


rule table_estimand_sensitivity:
    input:
        sensitivity="results/regime/estimand_sensitivity.parquet",
    output:
        csv="report/tables/estimand_sensitivity.csv",
        tex="report/tables/estimand_sensitivity.tex",
        html=report(
            "report/tables/estimand_sensitivity.html",
            caption="../report/table_estimand_sensitivity.rst",
            category="7 Tables",
            labels={"table": "estimand_sensitivity"},
        ),
    log:
        "logs/tables/estimand_sensitivity.log",
    benchmark:
        "results/benchmarks/tables/estimand_sensitivity.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        focal_px=config["rig"]["focal_px"],
        baseline_m=config["rig"]["baseline_m"],
    script:
        "../../scripts/table_estimand_sensitivity.py"


rule table_runtime:
    input:
        propagated=expand("results/propagated/{scenario}/{method}.parquet", scenario=SCENARIOS, method=METHODS),
        scenes=expand("results/scenes/{scenario}.parquet", scenario=SCENARIOS),
        bench=expand("results/benchmarks/montecarlo_shard/{scenario}/shard-{shard}.tsv", scenario=SCENARIOS, shard=SHARDS),
    output:
        csv="report/tables/runtime.csv",
        tex="report/tables/runtime.tex",
        html=report(
            "report/tables/runtime.html",
            caption="../report/table_runtime.rst",
            category="7 Tables",
            labels={"table": "runtime"},
        ),
    log:
        "logs/tables/runtime.log",
    benchmark:
        "results/benchmarks/tables/runtime.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        samples={s: config["scenarios"][s].get("samples", config["montecarlo"]["samples"]) for s in SCENARIOS},
    script:
        "../../scripts/table_runtime.py"


rule figures:
    input:
        figure_targets(),
        table_targets(),
        chapter_targets(),


rule chapter_results:
    input:
        thresholds="results/regime/thresholds.parquet",
        metrics=regime_inputs(),
        all_metrics=metrics_targets(),
        mc=expand("results/montecarlo/{scenario}.parquet", scenario=RECTIFIED_DEPTH),
        figures=figure_targets(),
        tables=table_targets(),
    output:
        tex="report/chapter3_results.tex",
    log:
        "logs/chapter_results.log",
    benchmark:
        "results/benchmarks/chapter_results.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        figures=list(FIGURES),
        captions={n: open(workflow.source_path(f"../report/{n}.rst")).read() for n in FIGURES},
        tables=table_names(),
        settings=canonical(
            dict(
                focal_px=config["rig"]["focal_px"],
                baseline_m=config["rig"]["baseline_m"],
                sigma_px=config["noise"]["sigma_px"],
                samples=config["montecarlo"]["samples"],
                coverage_level=config["metrics"]["coverage_level"],
                coverage_min=config["metrics"]["trust_coverage_min"],
                kl_max=config["metrics"]["trust_kl_max"],
                hellinger_max=config["metrics"]["trust_hellinger_max"],
                d_min_px=config["estimand"]["d_min_px"],
            )
        ),
        config=canonical({k: v for k, v in config.items() if k != "testing"}),
    script:
        "../../scripts/chapter_results.py"


rule chapter:
    input:
        fragment="report/chapter3_results.tex",
        figures=figure_targets(),
        tables=table_targets(),
    output:
        tex="report/chapter3.tex",
        pdf="report/chapter3.pdf",
    log:
        "logs/chapter.log",
    benchmark:
        "results/benchmarks/chapter.tsv"
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        page=PAGE,
    script:
        "../../scripts/chapter.py"
