# One rule per figure (rule figure_NAME <-> scripts/figure_NAME.py <-> report/figures/NAME.pdf|png),
# and one per table. They read only results/, so `snakemake figures` never reruns Monte Carlo.


#: The report's page: figures are drawn at this text width and font size.
PAGE = {"text_width_pt": config["report"]["text_width_pt"], "font_size_pt": config["report"]["font_size_pt"]}

ILLUSTRATION = dict(
    focal_px=config["rig"]["focal_px"],
    baseline_m=config["rig"]["baseline_m"],
    sigma_px=config["noise"]["sigma_px"],
    depth_m=config["report"]["illustration_depth_m"],
)

# name -> (inputs, params, category); a figure whose sweep is absent from the config is skipped
FIGURES = {
    "linearisation_1d": ({}, ILLUSTRATION, "1 Propagation in one dimension"),
    "unscented_1d": ({}, canonical(dict(ILLUSTRATION, **config["methods"]["unscented"])), "1 Propagation in one dimension"),
    "scene_layout": (
        {"scenes": expand("results/scenes/{scenario}.parquet", scenario=SCENARIOS)},
        {"image_width_px": config["rig"]["image_width_px"]},
        "2 Scenes",
    ),
    "ellipses_topview": (
        (
            {
                "scene": f"results/scenes/{RECTIFIED_DEPTH[0]}.parquet",
                "moments": f"results/montecarlo/{RECTIFIED_DEPTH[0]}.parquet",
                "propagated": expand("results/propagated/{s}/{m}.parquet", s=RECTIFIED_DEPTH[0], m=METHODS),
            }
            if RECTIFIED_DEPTH
            else None
        ),
        {
            "seed": config["seed"],
            "samples": (plan.scenario_samples(config, RECTIFIED_DEPTH[0]) if RECTIFIED_DEPTH else None),
            "block_size": config["montecarlo"]["block_size"],
            "level": config["metrics"]["coverage_level"],
        },
        "3 Depth",
    ),
    "bias_vs_depth": ({"metrics": regime_inputs()}, {}, "3 Depth"),
    "covariance_error_vs_depth": ({"metrics": regime_inputs()}, {}, "3 Depth"),
    "divergence_vs_depth": (
        {"metrics": regime_inputs()},
        {"hellinger_max": config["metrics"]["trust_hellinger_max"]},
        "3 Depth",
    ),
    "coverage_vs_depth": (
        {"metrics": regime_inputs()},
        {"trust_coverage_min": config["metrics"]["trust_coverage_min"]},
        "3 Depth",
    ),
    "error_vs_noise": ({"metrics": metrics_of("sigma_px")}, {}, "4 Noise and rig"),
    "error_vs_baseline": ({"metrics": metrics_of("baseline_m")}, {}, "4 Noise and rig"),
    "regime_map": (
        {"metrics": rectified_metrics(), "thresholds": "results/regime/thresholds.parquet"} if RECTIFIED_DEPTH else None,
        {"coverage_min": config["metrics"]["trust_coverage_min"], "hellinger_max": config["metrics"]["trust_hellinger_max"]},
        "5 Regime map",
    ),
    "ut_parameters": (
        {"study": expand("results/ut_parameters/{scenario}.parquet", scenario=RECTIFIED_DEPTH)},
        {},
        "6 UT parameters",
    ),
    "threshold_vs_limit": (
        {"curves": "results/regime/curves.parquet"},
        {
            "coverage_min": config["metrics"]["trust_coverage_min"],
            "hellinger_max": config["metrics"]["trust_hellinger_max"],
            "level": config["metrics"]["coverage_level"],
        },
        "5 Regime map",
    ),
    "calibration_share": ({"share": "results/calibration/share.parquet"}, {}, "10 Calibration"),
    "calibration_rigs": ({"rigs": "results/calibration/rigs.parquet"}, {}, "10 Calibration"),
    "realdata_errors": ({"matches": "results/realdata/matches.parquet"} if REALDATA else None, {}, "8 Real data"),
    "realdata_locking": ({"matches": "results/realdata/matches.parquet"} if REALDATA else None, {}, "8 Real data"),
    "realdata_matches": (
        {"matches": "results/realdata/matches.parquet"} if REALDATA else None,
        {"dataset": config["realdata"]["dataset"]},
        "8 Real data",
    ),
    "realdata_coverage": (
        {"coverage": "results/realdata/coverage.parquet"} if REALDATA else None,
        {"level": config["metrics"]["coverage_level"]},
        "8 Real data",
    ),
    "realdata_reliability": (
        {"reliability": "results/realdata/reliability.parquet"} if REALDATA else None,
        {},
        "8 Real data",
    ),
    "realdata_screening": (
        {"screening": "results/realdata/screening.parquet"} if REALDATA else None,
        {"level": config["metrics"]["coverage_level"]},
        "8 Real data",
    ),
    "noise_model_coverage": (
        (
            {"metrics": expand("results/metrics/{scenario}.parquet", scenario=NOISE_DEPTH)}
            if len(NOISE_MODELS_SWEPT) > 1
            else None
        ),
        {
            "models": [describe_spec(scenario_noise(s)) for s in NOISE_DEPTH],
            "trust_coverage_min": config["metrics"]["trust_coverage_min"],
        },
        "9 Noise models",
    ),
}
FIGURES = {k: v for k, v in FIGURES.items() if v[0] is not None and all(v[0].values())}


#: name -> (named inputs or None where the config has no such results, params): one rule each,
#: table_NAME <-> scripts/table_NAME.py <-> report/tables/NAME.csv|tex|html, caption workflow/report/table_NAME.rst.
TABLES = {
    "setup": ({}, {"config": canonical({k: v for k, v in config.items() if k != "testing"})}),
    "runtime": (
        {
            "timing_scene": f"results/scenes/{RECTIFIED_DEPTH[0] if RECTIFIED_DEPTH else SCENARIOS[0]}.parquet",
            "scenes": expand("results/scenes/{scenario}.parquet", scenario=SCENARIOS),
            "bench": expand(
                "results/benchmarks/montecarlo_shard/{scenario}/shard-{shard}.tsv", scenario=SCENARIOS, shard=SHARDS
            ),
        },
        {
            "samples": {s: plan.scenario_samples(config, s) for s in SCENARIOS},
            "methods": {m: method_params(SimpleNamespace(method=m)) for m in METHODS},
            "batch_points": config["report"]["runtime_batch_points"],
        },
    ),
    "estimand_sensitivity": (
        {"sensitivity": "results/regime/estimand_sensitivity.parquet"},
        {"focal_px": config["rig"]["focal_px"], "baseline_m": config["rig"]["baseline_m"]},
    ),
    "accuracy_summary": (
        {"metrics": regime_inputs()} if RECTIFIED_DEPTH else None,
        {
            "provenance": canonical(
                {"metrics": config["metrics"], "montecarlo": config["montecarlo"], "seed": config["seed"]}
            )
        },
    ),
    "regime_map": ({"thresholds": "results/regime/thresholds.parquet"} if RECTIFIED_DEPTH else None, {}),
    "calibration_share": ({"share": "results/calibration/share.parquet"}, {}),
    "calibration_rigs": ({"rigs": "results/calibration/rigs.parquet"}, {}),
    "regime_invariance": ({"invariance": "results/regime/invariance.parquet"}, {}),
    "realdata_noise": ({"matches": "results/realdata/matches.parquet"} if REALDATA else None, {}),
    "realdata_coverage": ({"coverage": "results/realdata/coverage.parquet"} if REALDATA else None, {}),
    "realdata_screening": ({"screening": "results/realdata/screening.parquet"} if REALDATA else None, {}),
    "realdata_edge_classes": ({"edge_classes": "results/realdata/edge_classes.parquet"} if REALDATA else None, {}),
}
TABLES = {k: v for k, v in TABLES.items() if v[0] is not None}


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
                "realdata_screening": "results/realdata/screening.parquet",
                "realdata_edge_classes": "results/realdata/edge_classes.parquet",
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
        ensemble_drawn=canonical(scenario_calibration(CALIBRATED_DEPTH[0])) if CALIBRATED_DEPTH else {},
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
