"""`advise` from a fresh process: the shipped-curves lookup, its `--verify` check, and the Monte Carlo sweep.

Runs `python -m stereo_uq advise` on the KITTI-like rig (a) as a user calls it (the lookup), (b) with
`--verify` (the lookup checked by a fresh Monte Carlo run at each method's boundary) and (c) with a uL-uR
correlation outside the shipped table (`--corr-u 0.95`: the quick sweep over d / sigma_d, then the same
checks), best of --repeats each, and prints the wall times and their ratios. Targets: (a) under 1 s,
(b) under 3 s (issue 29).

Run: python benchmarks/bench_advise.py [--repeats 3]
"""

import argparse
import sys

from _common import best_of

ARGS = [sys.executable, "-m", "stereo_uq", "advise", "--focal-px", "718.9", "--baseline-m", "0.54", "--sigma-px", "0.5"]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeats", type=int, default=3)
    n = ap.parse_args().repeats
    lookup, verify = best_of(ARGS, n), best_of(ARGS + ["--verify"], max(1, n // 2))
    swept = best_of(ARGS + ["--corr-u", "0.95"], 1)
    print(f"advise (lookup, fresh process): {lookup:.2f} s")
    print(f"advise --verify (lookup + boundary checks): {verify:.2f} s")
    print(f"advise --corr-u 0.95 (sweep + boundary checks): {swept:.2f} s")
    print(f"ratios: verify / lookup {verify / lookup:.1f}x, sweep / verify {swept / verify:.1f}x")


if __name__ == "__main__":
    main()
