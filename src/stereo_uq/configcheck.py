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
    for name, sc in config["scenarios"].items():
        key = f"scenarios.{name}.samples" if "samples" in sc else "montecarlo.samples"
        K = mc.block_sizes(sc.get("samples", m["samples"]), m["block_size"]).size
        if K < m["groups"]:
            raise ValueError(
                f"{key} / montecarlo.block_size gives {K} block(s), fewer than montecarlo.groups = {m['groups']}"
            )
        if m["shards"] > K:
            raise ValueError(f"montecarlo.shards = {m['shards']} exceeds the {K} blocks of {key} / montecarlo.block_size")
        k_diag = -(-min(config["metrics"]["coverage_samples"], sc.get("samples", m["samples"])) // m["block_size"])
        if k_diag < 2:
            raise ValueError(
                f"metrics.coverage_samples = {config['metrics']['coverage_samples']} gives {k_diag} block(s) of "
                f"montecarlo.block_size = {m['block_size']} for scenario {name}; the inverse-depth moments need at least 2"
            )
    ut = config["methods"]["unscented"]
    try:
        unscented_weights(4, ut["alpha"], ut["beta"], ut["kappa"])
    except ValueError as exc:
        raise ValueError(f"methods.unscented: {exc}") from None
    return {name: build_scene(name, config) for name in config["scenarios"]}
