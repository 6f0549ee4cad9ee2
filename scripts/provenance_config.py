"""Rule `provenance_config`: the effective config of the run, once, so that the `config_sha256` every
results table records can be looked up.

No inputs. Output: results/provenance/config-<first 16 hex digits of the SHA-256>.json.
"""

import json

from stereo_uq.core.joblog import setup_logging
from stereo_uq.pipeline import store as io
from stereo_uq.pipeline.store import atomic_path


def main(out_path, config, sha256, log_path=None):
    log = setup_logging(log_path)
    if io.config_sha256(config) != sha256:
        raise ValueError("the config to record does not have the SHA-256 the workflow computed")
    record = {"config_sha256": sha256, "package_versions": io.package_versions(), "config": config}
    with atomic_path(out_path) as tmp:
        tmp.write_text(json.dumps(record, indent=1, sort_keys=True, default=str) + "\n")
    log.info("wrote %s (config SHA-256 %s)", out_path, sha256)


if "snakemake" in globals():
    main(snakemake.output.config, dict(snakemake.params.config), snakemake.params.sha256, snakemake.log[0])
