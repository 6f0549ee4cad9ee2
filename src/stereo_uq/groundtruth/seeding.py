"""A scenario's seed: the root seed and a stable key of the scenario's name, the first two entries of every
``SeedSequence([root_seed, scenario, point, block])`` (the reproducibility contract)."""
from __future__ import annotations

import hashlib

__all__ = ["scenario_seed", "scenario_key"]

def scenario_seed(seed: int, name: str) -> tuple[int, int]:
    """The seed of scenario ``name``'s Monte Carlo: ``(root seed, scenario_key(name))`` (then point, block)."""
    return int(seed), scenario_key(name)


def scenario_key(name: str) -> int:
    """A stable 31-bit integer for a scenario name, used in its seeds."""
    return int(hashlib.sha256(name.encode()).hexdigest()[:8], 16) & 0x7FFFFFFF
