"""`advise` from a fresh process: the shipped-curves lookup against the Monte Carlo sweep it replaces.

Runs `python -m stereo_uq advise` on the KITTI-like rig (a) as a user calls it (the lookup) and (b) with
`--verify` (the quick sweep and boundary checks), best of --repeats each, and prints both wall times and
their ratio. Target: (a) under 1 s.

Run: python benchmarks/bench_advise.py [--repeats 3]
"""

import argparse
import subprocess
import sys
import time

ARGS = [sys.executable, "-m", "stereo_uq", "advise", "--focal-px", "718.9", "--baseline-m", "0.54", "--sigma-px", "0.5"]


def best_of(cmd, repeats):
    best = float("inf")
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True)
        best = min(best, time.perf_counter() - t0)
    return best


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    n = ap.parse_args().repeats
    lookup, verify = best_of(ARGS, n), best_of(ARGS + ["--verify"], max(1, n // 2))
    print(f"advise (lookup, fresh process): {lookup:.2f} s")
    print(f"advise --verify (sweep + checks): {verify:.2f} s")
    print(f"ratio verify / lookup: {verify / lookup:.1f}x")


if __name__ == "__main__":
    main()
