# stereo-uq: linearisation vs the scaled unscented transform for stereo
# triangulation, judged against Monte Carlo. See README.md.
from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

from stereo_uq.configcheck import prepare_config

min_version("9.0")

# `snakemake --configfile X` runs X alone (not merged over the full config).
if not workflow.overwrite_configfiles:

    configfile: "config/config.yaml"


# one-setting overrides (`--config noise='{sigma_px: 1.0}'`) and rig.calibration, then the schema
try:
    prepare_config(config, "workflow/schemas/config.schema.yaml")
except ValueError as exc:
    raise WorkflowError(f"invalid config: {exc}")
validate(config, "workflow/schemas/config.schema.yaml")


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/scenes.smk"
include: "workflow/rules/montecarlo.smk"
include: "workflow/rules/propagate.smk"
include: "workflow/rules/metrics.smk"
include: "workflow/rules/figures.smk"


# Cheap rules run where snakemake runs, also under a cluster executor; Monte Carlo shards
# and metrics are the cluster's work.
localrules:
    all,
    data,
    figures,
    scenes,
    propagate,
    montecarlo_merge,
    ut_parameters,
    regime,
    table_setup,
    table_accuracy_summary,
    table_regime_map,
    table_runtime,
    table_estimand_sensitivity,
    chapter_results,
    chapter,
    provenance_config,


workflow.localrules(*(f"figure_{name}" for name in FIGURES))


rule all:
    default_target: True
    input:
        all_targets(),
