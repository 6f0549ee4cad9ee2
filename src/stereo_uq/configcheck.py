"""Checks of a (schema-validated) config that a JSON schema cannot express.

Run by the Snakefile while the DAG is built, so a bad config fails before any
job runs; every message names the offending key and value.
"""

from __future__ import annotations

from . import montecarlo as mc
from .propagate import unscented_weights
from .scenes import build_scene

__all__ = ["check_config"]


def check_config(config: dict) -> dict[str, object]:
    """Raise ``ValueError`` naming the key if ``config`` cannot run; return the built scenes.

    Checks: enough blocks for the jackknife groups and shards, valid UT
    parameters, coverage samples within the run, and that every point of every
    scenario is in front of both cameras and inside both images.
    """
    m = config["montecarlo"]
    K = mc.block_sizes(m["samples"], m["block_size"]).size
    if K < m["groups"]:
        raise ValueError(
            f"montecarlo.samples / montecarlo.block_size gives {K} block(s), fewer than montecarlo.groups = {m['groups']}"
        )
    if m["shards"] > K:
        raise ValueError(f"montecarlo.shards = {m['shards']} exceeds the {K} blocks of samples / block_size")
    ut = config["methods"]["unscented"]
    try:
        unscented_weights(4, ut["alpha"], ut["beta"], ut["kappa"])
    except ValueError as exc:
        raise ValueError(f"methods.unscented: {exc}") from None
    if config["metrics"]["coverage_samples"] > m["samples"]:
        raise ValueError(
            f"metrics.coverage_samples = {config['metrics']['coverage_samples']} exceeds montecarlo.samples = {m['samples']}"
        )
    return {name: build_scene(name, config) for name in config["scenarios"]}
