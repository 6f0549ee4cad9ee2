# Helpers shared by the rules: config checks, target lists, parameter dicts.
import json
import sys
from types import SimpleNamespace

from snakemake.exceptions import WorkflowError

from stereo_uq.pipeline.plan import scenario_calibration as calibration_of
from stereo_uq.pipeline.configcheck import check_config
from stereo_uq.pipeline.plan import curve_sets
from stereo_uq.pipeline.store import config_sha256, effective_config
from stereo_uq.geometry.noise import describe_spec
from stereo_uq.pipeline.stages import effective_estimator

try:
    check_config(config)
except ValueError as exc:
    raise WorkflowError(f"invalid config: {exc}")

SCENARIOS = list(config["scenarios"])
#: The effective config's SHA-256: every results table records it; the config itself is written once here.
CONFIG_SHA256 = config_sha256(config)
PROVENANCE_CONFIG = f"results/provenance/config-{CONFIG_SHA256[:16]}.json"
SHARDS = list(range(config["montecarlo"]["shards"]))
#: The curve sets of rule regime_curves_part (stereo_uq.pipeline.plan.curve_sets), by index.
CURVE_PARTS = list(range(len(curve_sets(config["regime_curves"]))))
METHODS = list(config["methods"]["enabled"])


wildcard_constraints:
    scenario="|".join(SCENARIOS),
    shard=r"\d+",
    part=r"\d+",
    method="|".join(METHODS),


def canonical(obj):
    """Dicts with recursively sorted keys: Snakemake compares params by repr, so the key order
    of a YAML file must not look like a change."""
    if isinstance(obj, dict):
        return {k: canonical(obj[k]) for k in sorted(obj)}
    if isinstance(obj, list):
        return [canonical(v) for v in obj]
    return obj


def scenario_config(wildcards):
    """Everything that determines a scene: the scenario and the shared rig/noise/defaults."""
    return canonical(
        {
            "scenario": config["scenarios"][wildcards.scenario],
            "rig": config["rig"],
            "noise": {k: config["noise"][k] for k in ("sigma_px", "corr_u", "corr_v")},
            "defaults": config["defaults"],
        }
    )


def method_params(wildcards):
    m = wildcards.method
    return canonical(dict(config["methods"].get(m, {})) if m in ("unscented", "gauss_hermite") else {})


def trust_limits():
    """criterion -> limit of stereo_uq.evaluation.thresholds.CRITERIA, from config."""
    m = config["metrics"]
    return {"coverage": m["trust_coverage_min"], "hellinger": m["trust_hellinger_max"], "kl": m["trust_kl_max"]}


def default_rig():
    """The configured rig and noise, for converting d / sigma_d thresholds into depths."""
    return {
        "focal_px": config["rig"]["focal_px"],
        "baseline_m": config["rig"]["baseline_m"],
        "sigma_px": config["noise"]["sigma_px"],
        "corr_u": config["noise"]["corr_u"],
    }


def scenario_samples(wildcards):
    return config["scenarios"][wildcards.scenario].get("samples", config["montecarlo"]["samples"])


NOISE_KEYS = ("model", "dof", "outlier_fraction", "outlier_scale", "empirical_scale")


def scenario_noise(name):
    """The scenario's pixel noise model: noise.* overlaid with scenarios.NAME.noise_model."""
    merged = {k: config["noise"][k] for k in NOISE_KEYS}
    merged.update(config["scenarios"][name].get("noise_model", {}))
    return canonical(merged)


def scenario_calibration(name):
    """The scenario's calibration sigmas: noise.calibration overlaid with scenarios.NAME.calibration."""
    return canonical(calibration_of(config, name))


def calibrated_scenario(name):
    """Whether the scenario's Monte Carlo draws the rig's parameters too (any non-zero sigma)."""
    return any(v > 0 for v in scenario_calibration(name).values())


def noise_inputs(wildcards):
    """The real matches an empirical noise model resamples (nothing for the other models)."""
    if scenario_noise(wildcards.scenario)["model"] == "empirical":
        return {"errors": "results/realdata/matches.parquet"}
    return {}


def mc_settings(*drop):
    """Input function: the scenario's Monte Carlo settings (stereo_uq.groundtruth.settings.MonteCarloSettings) as a
    dict, without the fields in ``drop`` (those the rule's stage does not use, so that changing them
    does not rerun it)."""

    def settings(wildcards):
        values = {
            "seed": config["seed"],
            "samples": scenario_samples(wildcards),
            "block_size": config["montecarlo"]["block_size"],
            "groups": config["montecarlo"]["groups"],
            "d_min_px": config["estimand"]["d_min_px"],
            "estimator": scenario_estimator(wildcards),
            "noise": {k: v for k, v in scenario_noise(wildcards.scenario).items() if k != "empirical_scale"},
            "calibration": scenario_calibration(wildcards.scenario),
        }
        return canonical({k: v for k, v in values.items() if k not in drop})

    return settings


def scenario_estimator(wildcards):
    """montecarlo.estimator where it applies (rectified scenarios), plain elsewhere."""
    sc = config["scenarios"][wildcards.scenario]
    return effective_estimator(
        config["montecarlo"]["estimator"],
        sc["geometry"],
        scenario_noise(wildcards.scenario)["model"],
        calibrated_scenario(wildcards.scenario),
    )


def coverage_samples(wildcards):
    """Coverage and quantiles use the run's first blocks: at most the scenario's samples."""
    return min(config["metrics"]["coverage_samples"], scenario_samples(wildcards))


def scenarios_with_sweep(*sweeps):
    return [s for s in SCENARIOS if config["scenarios"][s]["sweep"] in sweeps]


def mc_shards(wildcards):
    return expand("results/montecarlo/{scenario}/shard-{shard}.parquet", scenario=wildcards.scenario, shard=SHARDS)


def propagated(wildcards):
    return expand("results/propagated/{scenario}/{method}.parquet", scenario=wildcards.scenario, method=METHODS)


def metrics_targets():
    return expand("results/metrics/{scenario}.parquet", scenario=SCENARIOS)


def realdata_targets():
    return ["results/realdata/matches.parquet", "results/realdata/coverage.parquet"] if REALDATA else []


def data_targets():
    return (
        metrics_targets()
        + [PROVENANCE_CONFIG]
        + realdata_targets()
        + [
            "results/regime/curves.parquet",
            "results/regime/invariance.parquet",
            "results/calibration/share.parquet",
            "results/calibration/rigs.parquet",
        ]
    )


def metrics_of(*sweeps):
    return expand("results/metrics/{scenario}.parquet", scenario=scenarios_with_sweep(*sweeps))


DEPTH = scenarios_with_sweep("depth_m")
#: Rectified depth sweeps with calibration uncertainty drawn (the ensemble view of the calibration study).
CALIBRATED_DEPTH = [s for s in DEPTH if calibrated_scenario(s)]
#: Rectified depth sweeps under the chapter's Gaussian noise (the regime map's); and under every noise model.
NOISE_DEPTH = [s for s in DEPTH if config["scenarios"][s]["geometry"] == "rectified" and s not in CALIBRATED_DEPTH]
RECTIFIED_DEPTH = [s for s in NOISE_DEPTH if scenario_noise(s)["model"] == "gaussian"]
REALDATA = config["realdata"]["enabled"]
NOISE_MODELS_SWEPT = {scenario_noise(s)["model"] for s in NOISE_DEPTH}


def regime_inputs():
    """Thresholds come from the rectified depth sweeps (dense and monotone in d / sigma_d)."""
    return expand("results/metrics/{scenario}.parquet", scenario=RECTIFIED_DEPTH)


def rectified_metrics():
    return expand(
        "results/metrics/{scenario}.parquet",
        scenario=[
            s
            for s in SCENARIOS
            if config["scenarios"][s]["geometry"] == "rectified"
            and scenario_noise(s)["model"] == "gaussian"
            and not calibrated_scenario(s)
        ],
    )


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
            "samples": (
                config["scenarios"][RECTIFIED_DEPTH[0]].get("samples", config["montecarlo"]["samples"])
                if RECTIFIED_DEPTH
                else None
            ),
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


def figure_targets():
    return [f"report/figures/{n}.{ext}" for n in FIGURES for ext in ("pdf", "png")]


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
            "samples": {s: config["scenarios"][s].get("samples", config["montecarlo"]["samples"]) for s in SCENARIOS},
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
}
TABLES = {k: v for k, v in TABLES.items() if v[0] is not None}


def caption_of(name):
    """A caption (workflow/report/NAME.rst, rendered with the config as Snakemake's report renders it) as
    LaTeX and as plain text: the one source of a table's or figure's caption."""
    from stereo_uq.report.chapter import render_caption, rst_to_latex, rst_to_text

    with open(workflow.source_path(f"../report/{name}.rst")) as fh:
        rst = render_caption(fh.read(), {k: v for k, v in config.items() if k != "testing"})
    return {"tex": rst_to_latex(rst), "text": rst_to_text(rst)}


def table_names():
    return list(TABLES)


def table_targets():
    return [f"report/tables/{n}.{ext}" for n in table_names() for ext in ("csv", "tex", "html")]


def chapter_targets():
    return ["report/chapter3_results.tex"] if RECTIFIED_DEPTH else []


def pdf_targets():
    """report/chapter3.pdf where pdflatex can build it; otherwise a note (the rest of the workflow runs)."""
    import shutil

    if not RECTIFIED_DEPTH:
        return []
    if shutil.which("pdflatex") is None:
        print(
            "note: pdflatex is not on the PATH, so report/chapter3.pdf is not built; install TeX Live "
            "(Debian: texlive-latex-base texlive-latex-recommended), then run `snakemake --cores 2 chapter`",
            file=sys.stderr,
        )
        return []
    return ["report/chapter3.pdf"]


def all_targets():
    return data_targets() + figure_targets() + table_targets() + chapter_targets() + pdf_targets()
