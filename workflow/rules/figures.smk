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
        localrule: True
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


for _name, (_inputs, _params) in TABLES.items():

    rule:
        name:
            f"table_{_name}"
        input:
            **_inputs,
        output:
            csv=f"report/tables/{_name}.csv",
            tex=f"report/tables/{_name}.tex",
            html=report(
                f"report/tables/{_name}.html",
                caption=f"../report/table_{_name}.rst",
                category="7 Tables",
                labels={"table": _name},
            ),
        log:
            f"logs/tables/{_name}.log",
        benchmark:
            f"results/benchmarks/tables/{_name}.tsv"
        localrule: True
        threads: 1
        resources:
            mem_mb=500,
            runtime=5,
        params:
            **_params,
            caption=caption_of(f"table_{_name}"),
            table=_name,  # bound now, as for the figures
        script:
            "../../scripts/table_{params.table}.py"


rule figures:
    input:
        figure_targets(),
        table_targets(),
        chapter_targets(),
    localrule: True


rule chapter_results:
    input:
        **(
            {
                "realdata_matches": "results/realdata/matches.parquet",
                "realdata_coverage": "results/realdata/coverage.parquet",
            }
            if REALDATA
            else {}
        ),
        thresholds="results/regime/thresholds.parquet",
        metrics=regime_inputs(),
        all_metrics=metrics_targets(),
        mc=expand("results/montecarlo/{scenario}.parquet", scenario=RECTIFIED_DEPTH),
        figures=figure_targets(),
        tables=table_targets(),
        curves="results/regime/curves.parquet",
        share="results/calibration/share.parquet",
        rigs="results/calibration/rigs.parquet",
        invariance="results/regime/invariance.parquet",
        calibrated=expand("results/metrics/{scenario}.parquet", scenario=CALIBRATED_DEPTH),
    output:
        tex="report/chapter3_results.tex",
    log:
        "logs/chapter_results.log",
    benchmark:
        "results/benchmarks/chapter_results.tsv"
    localrule: True
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        figures=list(FIGURES),
        captions={n: caption_of(n)["tex"] for n in FIGURES},
        tables=table_names(),
        calibration_study=canonical(config["calibration_study"]),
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
    localrule: True
    threads: 1
    resources:
        mem_mb=1000,
        runtime=10,
    params:
        page=PAGE,
    script:
        "../../scripts/chapter.py"
