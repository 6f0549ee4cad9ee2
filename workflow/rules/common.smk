# Helpers shared by the rules: config checks, target lists, parameter dicts.
import json

from snakemake.exceptions import WorkflowError

from stereo_uq.configcheck import check_config

try:
    SCENES = check_config(config)
except ValueError as exc:
    raise WorkflowError(f"invalid config: {exc}")

SCENARIOS = list(config["scenarios"])
SHARDS = list(range(config["montecarlo"]["shards"]))
METHODS = list(config["methods"]["enabled"])


wildcard_constraints:
    scenario="|".join(SCENARIOS),
    shard=r"\d+",
    method="|".join(METHODS),


def scenario_config(wildcards):
    """Everything that determines a scene: the scenario and the shared rig/noise/defaults."""
    return {
        "scenario": config["scenarios"][wildcards.scenario],
        "rig": config["rig"],
        "noise": config["noise"],
        "defaults": config["defaults"],
    }


def method_params(wildcards):
    m = wildcards.method
    return dict(config["methods"].get(m, {})) if m in ("unscented", "gauss_hermite") else {}


def scenarios_with_sweep(*sweeps):
    return [s for s in SCENARIOS if config["scenarios"][s]["sweep"] in sweeps]


def mc_shards(wildcards):
    return expand("results/montecarlo/{scenario}/shard-{shard}.parquet", scenario=wildcards.scenario, shard=SHARDS)


def propagated(wildcards):
    return expand("results/propagated/{scenario}/{method}.parquet", scenario=wildcards.scenario, method=METHODS)


def data_targets():
    return expand("results/metrics/{scenario}.parquet", scenario=SCENARIOS)
