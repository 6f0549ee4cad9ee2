# stereo-uq: linearisation vs the scaled unscented transform for stereo
# triangulation, judged against Monte Carlo. See README.md.
from snakemake.exceptions import WorkflowError
from snakemake.utils import min_version, validate

from stereo_uq.pipeline.configcheck import prepare_config, validation_summary

min_version("9.0")

# The full chapter experiment, unless `--configfile X` gave a complete config (one with scenarios): then
# X runs alone instead of being merged over it. `--config key=value` applies on top either way.
if "scenarios" not in config:

    configfile: "config/config.yaml"


# one-setting overrides (`--config noise='{sigma_px: 1.0}'`) and rig.calibration, then the schema
try:
    prepare_config(config, "workflow/schemas/config.schema.yaml")
except ValueError as exc:
    raise WorkflowError(f"invalid config: {exc}")
try:
    validate(config, "workflow/schemas/config.schema.yaml")
except WorkflowError as exc:  # one line naming the key, not the whole schema and config
    raise WorkflowError(f"invalid config: {validation_summary(str(exc))}") from None


report: "workflow/report/workflow.rst"


include: "workflow/rules/common.smk"
include: "workflow/rules/scenes.smk"
include: "workflow/rules/montecarlo.smk"
include: "workflow/rules/metrics.smk"
include: "workflow/rules/realdata.smk"
include: "workflow/rules/figures.smk"


# Cheap rules run where snakemake runs, also under a cluster executor (`localrule: True` in each);
# Monte Carlo shards and metrics are the cluster's work.


rule all:
    default_target: True
    input:
        all_targets(),
    localrule: True
