"""Precision per CPU-second: plain vs control-variate (antithetic + second-order Taylor) Monte Carlo.

For one point at each d/sigma_d on the default rig (on the declared estimand d > 0.25 px), both
estimators run on the same number of samples in the same process, with ``--seeds`` seeds each;
printed are the standard errors of mean(Z) and var(Z) (root mean square of the runs' jackknife
standard errors), the seconds per run, and the variance ratios ``se_plain^2 / se_cv^2`` at equal
samples and at equal CPU time (equal samples x t_plain / t_cv). Near the boundary one run's
jackknife error of var(Z) is itself noisy (heavy tail: at d/sigma_d = 10 single-seed ratios range
over 8-60), hence several seeds; the last column is the equal-samples ratio of the spreads of the
var(Z) estimates across seeds, an independent check. Target: the equal-CPU-time ratio of var(Z)
>= 10 at d/sigma_d >= 10.

Run: python benchmarks/bench_variance_reduction.py [--samples N] [--seeds S]
"""

import argparse
import time

import numpy as np
from _common import machine

from stereo_uq.geometry.estimand import depth_at_ratio, kept_probability, sigma_disparity_px
from stereo_uq.geometry.models import build_model
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth import variance_reduction as vr
from stereo_uq.propagation.propagators import second_order

D_MIN = 0.25
BLOCK = 2**16


def run(ratio: float, samples: int, seed: int = 1):
    model = build_model("rectified", 718.856, 0.5372, 607.1928, 185.2157)
    st = model.rectified
    mu = st.project(np.array([[1.0, 0.5, depth_at_ratio(st.focal_px, st.baseline_m, ratio, sigma_disparity_px(0.5))]]))
    cov = pixel_covariance(np.array([0.5]))
    func = model.conditioned(D_MIN)
    t0 = time.perf_counter()
    plain = mc.moments(func, mu, cov, samples, seed, BLOCK)
    t_plain = time.perf_counter() - t0
    t0 = time.perf_counter()
    f0, J, H = st.triangulate(mu), st.jacobian(mu), st.hessian(mu)
    mq, cq = second_order(st.triangulate, mu, cov, st.jacobian, st.hessian)
    eq, eqq = vr.taylor_moments(mq, cq, f0)
    p = kept_probability(st.disparity(mu), st.sigma_disparity(cov), D_MIN)
    ps, cs = vr.cv_block_statistics(func, J, H, mu, cov, samples, seed, BLOCK)
    cv, _ = vr.finalise_cv(ps, cs, eq, eqq, f0, p)
    t_cv = time.perf_counter() - t0
    return plain, cv, t_plain, t_cv


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--samples", type=int, default=2**21)
    ap.add_argument("--seeds", type=int, default=8)
    args = ap.parse_args()
    print(f"machine: {machine()}; {args.samples} samples per run, {args.seeds} seeds, block {BLOCK}, "
          "16 jackknife groups")
    print(f"{'d/sd':>5} {'se mean(Z) plain':>17} {'cv':>10} {'se var(Z) plain':>16} {'cv':>10} {'t plain':>8} "
          f"{'t cv':>7} {'mean: eq-n':>10} {'eq-CPU':>8} {'var: eq-n':>10} {'eq-CPU':>8} {'spread eq-n':>11}")
    for ratio in (40.0, 20.0, 10.0, 8.0, 5.0):
        runs = [run(ratio, args.samples, seed) for seed in range(1, args.seeds + 1)]
        rms = lambda a: float(np.sqrt(np.mean(np.square(a))))
        sm = [rms([r[k].mean_se[0, 2] for r in runs]) for k in (0, 1)]
        sv = [rms([r[k].cov_se[0, 2, 2] for r in runs]) for k in (0, 1)]
        spread = [np.var([r[k].cov[0, 2, 2] for r in runs], ddof=1) for k in (0, 1)]
        tp, tc = (float(np.mean([r[k] for r in runs])) for k in (2, 3))
        rm, rv = (sm[0] / sm[1]) ** 2, (sv[0] / sv[1]) ** 2
        print(f"{ratio:5.0f} {sm[0]:17.3g} {sm[1]:10.3g} {sv[0]:16.3g} {sv[1]:10.3g} {tp:8.2f} {tc:7.2f} "
              f"{rm:10.3g} {rm * tp / tc:8.3g} {rv:10.3g} {rv * tp / tc:8.3g} {spread[0] / spread[1]:11.3g}")


if __name__ == "__main__":
    main()
