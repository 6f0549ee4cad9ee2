"""Overhead of `triangulate_with_uncertainty` on 1e6 points beyond the propagators it calls.

The same process times (a) the whole call with `method="auto"` and a given regime table, and (b) only the
propagator calls it makes on the same subsets (the Cartesian methods it chose, and the inverse-depth
linearisation every point gets). Target: (a) - (b) well under a second for 1e6 points.

Run: python benchmarks/bench_uncertainty.py [--points N]
"""

import argparse

import numpy as np
import pandas as pd

from _common import interleaved_best, machine
from stereo_uq import linearised, tune_allocator, unscented
from stereo_uq.noise import pixel_covariance
from stereo_uq.stereo import RectifiedStereo
from stereo_uq.uncertainty import COST_ORDER, triangulate_with_uncertainty


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--points", type=int, default=10**6)
    n = ap.parse_args().points
    tune_allocator()
    rig = RectifiedStereo(718.856, 0.5372, 607.1928, 185.2157)
    rng = np.random.default_rng(0)
    P = np.column_stack([rng.uniform(-3, 3, n), rng.uniform(-1, 1, n), rng.uniform(3, 60, n)])
    px = rig.project(P) + rng.normal(0, 0.5, (n, 4))
    thr = pd.DataFrame([{"method": m, "criterion": "verdict", "threshold": t, "threshold_low": t, "threshold_high": t,
                         "status": "crossed", "range_min": 3.0}
                        for m, t in zip(COST_ORDER, (12.0, 11.0, 11.2, 11.4, 11.3))])
    r = triangulate_with_uncertainty(px, rig, 0.5, thresholds=thr)
    cov = pixel_covariance(np.full(n, 0.5))
    lin, ut = r.method == "linearised", r.method == "unscented"

    def methods_alone():
        linearised(rig.triangulate, px[lin], cov[lin], jacobian=rig.jacobian)
        unscented(rig.triangulate, px[ut], cov[ut])
        linearised(rig.inverse_depth, px, cov, jacobian=rig.inverse_depth_jacobian)

    t = interleaved_best({"call": lambda: triangulate_with_uncertainty(px, rig, 0.5, thresholds=thr),
                          "methods": methods_alone}, rounds=3)
    best, methods = t["call"], t["methods"]
    print(f"machine: {machine()}; {n} points ({lin.sum()} linearised, {ut.sum()} unscented)")
    print(f"triangulate_with_uncertainty: {best:.3f} s; the propagator calls alone: {methods:.3f} s; "
          f"overhead {best - methods:.3f} s ({(best - methods) / n * 1e9:.0f} ns per point)")


if __name__ == "__main__":
    main()
