"""Shared helpers of the benchmark scripts: timing and a machine description."""

import os
import time


def interleaved_best(runs: dict, rounds: int = 7) -> dict:
    """Best wall-clock time of each ``runs[name]()`` over ``rounds`` interleaved rounds, after one
    warm-up call each: this machine's speed drifts by tens of % within a minute, and interleaving
    exposes every candidate to the same drift."""
    best = {k: float("inf") for k in runs}
    for fn in runs.values():
        fn()
    for _ in range(rounds):
        for k, fn in runs.items():
            t = time.perf_counter()
            fn()
            best[k] = min(best[k], time.perf_counter() - t)
    return best


def machine() -> str:
    from stereo_uq.report.tables import machine_description

    return f"{machine_description()}, OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', 'unset')}"
