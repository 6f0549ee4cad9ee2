"""Shared helpers of the benchmark scripts: timing and a machine description."""

import os
import time


def best_of(fn, repeat=3):
    """Best wall-clock time of ``repeat`` calls (after one warm-up call)."""
    fn()
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return min(times)


def machine() -> str:
    from stereo_uq.tables import machine_description

    return f"{machine_description()}, OPENBLAS_CORETYPE={os.environ.get('OPENBLAS_CORETYPE', 'unset')}"
