"""Shared helpers of the benchmark scripts: timing and a machine description."""

import os
import subprocess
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


def timed(cmd, cwd=None) -> float:
    """Wall-clock seconds of one run of the command ``cmd`` (a fresh process); its output if it fails."""
    t = time.perf_counter()
    proc = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True)
    if proc.returncode != 0:
        raise SystemExit(f"{' '.join(map(str, cmd))} failed ({proc.returncode}):\n{proc.stdout[-2000:]}\n"
                         f"{proc.stderr[-2000:]}")
    return time.perf_counter() - t


def best_of(cmd, repeats: int = 3, cwd=None) -> float:
    """The best of ``repeats`` :func:`timed` runs of ``cmd``."""
    return min(timed(cmd, cwd) for _ in range(repeats))
