# One rule per figure (rule figure_NAME <-> scripts/figure_NAME.py <-> report/figures/NAME.pdf|png),
# and one per table. They read only results/, so `snakemake figures` never reruns Monte Carlo.


def metrics_of(*sweeps):
    return expand("results/metrics/{scenario}.parquet", scenario=scenarios_with_sweep(*sweeps))


DEPTH = scenarios_with_sweep("depth_m")
ILLUSTRATION = dict(
    focal_px=config["rig"]["focal_px"],
    baseline_m=config["rig"]["baseline_m"],
    sigma_px=config["noise"]["sigma_px"],
    depth_m=config["report"]["illustration_depth_m"],
)

# name -> (inputs, params, category); a figure whose sweep is absent from the config is skipped
FIGURES = {
    "linearisation_1d": ({}, ILLUSTRATION, "1 Propagation in one dimension"),
    "unscented_1d": ({}, dict(ILLUSTRATION, **config["methods"]["unscented"]), "1 Propagation in one dimension"),
    "scene_layout": ({"scenes": expand("results/scenes/{scenario}.parquet", scenario=SCENARIOS)},
                     {"image_width_px": config["rig"]["image_width_px"]}, "2 Scenes"),
    "ellipses_topview": ({"scene": f"results/scenes/{DEPTH[0]}.parquet",
                          "moments": f"results/montecarlo/{DEPTH[0]}.parquet",
                          "propagated": expand("results/propagated/{s}/{m}.parquet", s=DEPTH[0], m=METHODS)}
                         if DEPTH else None,
                         {"seed": config["seed"], "block_size": config["montecarlo"]["block_size"],
                          "level": config["metrics"]["coverage_level"]}, "3 Depth"),
    "bias_vs_depth": ({"metrics": metrics_of("depth_m")}, {}, "3 Depth"),
    "covariance_error_vs_depth": ({"metrics": metrics_of("depth_m")}, {}, "3 Depth"),
    "divergence_vs_depth": ({"metrics": metrics_of("depth_m")}, {}, "3 Depth"),
    "coverage_vs_depth": ({"metrics": metrics_of("depth_m")},
                          {"trust_coverage_min": config["metrics"]["trust_coverage_min"]}, "3 Depth"),
    "error_vs_noise": ({"metrics": metrics_of("sigma_px")}, {}, "4 Noise and rig"),
    "error_vs_baseline": ({"metrics": metrics_of("baseline_m")}, {}, "4 Noise and rig"),
}
FIGURES = {k: v for k, v in FIGURES.items() if v[0] is not None and all(v[0].values())}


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
            figure=_name,  # bound now; `script:` is resolved per job, after the loop has moved on
            **_params,
        script:
            "../../scripts/figure_{params.figure}.py"


rule table_setup:
    output:
        csv="report/tables/setup.csv",
        tex="report/tables/setup.tex",
    log:
        "logs/tables/setup.log",
    benchmark:
        "results/benchmarks/tables/setup.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        config={k: v for k, v in config.items() if k != "testing"},
    script:
        "../../scripts/table_setup.py"


rule table_accuracy_summary:
    input:
        metrics=metrics_of("depth_m"),
    output:
        csv="report/tables/accuracy_summary.csv",
        tex="report/tables/accuracy_summary.tex",
    log:
        "logs/tables/accuracy_summary.log",
    benchmark:
        "results/benchmarks/tables/accuracy_summary.tsv"
    threads: 1
    resources:
        mem_mb=500,
        runtime=5,
    params:
        provenance={"metrics": config["metrics"], "montecarlo": config["montecarlo"], "seed": config["seed"]},
    script:
        "../../scripts/table_accuracy_summary.py"


def figure_targets():
    return [f"report/figures/{n}.{ext}" for n in FIGURES for ext in ("pdf", "png")]


def table_targets():
    names = ["setup"] + (["accuracy_summary"] if DEPTH else [])
    return [f"report/tables/{n}.{ext}" for n in names for ext in ("csv", "tex")]


rule figures:
    input:
        figure_targets(),
        table_targets(),
