"""``python -m stereo_uq advise``: the depth range in which each propagator is trustworthy for a user's rig.

For the given rectified rig and pixel noise, a quick Monte Carlo sweep over
d / sigma_d (a point on the optical axis at each depth) scores every method by
coverage of its ellipsoid and KL(MC || method); the trust thresholds of
:mod:`stereo_uq.regime` turn into a maximum depth ``Z* = f b / (t sigma_d)``,
and a second, independent MC run (another seed) at ``Z*`` checks the boundary.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from . import montecarlo as mc
from .metrics import metrics_with_uncertainty
from .pipeline import propagate_points
from .propagate import PROPAGATORS
from .regime import trust_thresholds
from .scenes import pixel_covariance
from .stereo import RectifiedStereo

__all__ = ["advise", "main"]


def _score(stereo, depths, sigma_px, corr_u, methods, samples, seed, level):
    P = np.column_stack([np.zeros_like(depths), np.zeros_like(depths), depths])
    mu = stereo.project(P)
    cov = pixel_covariance(np.full(len(depths), sigma_px), corr_u)
    block = 8192
    res = mc.moments(stereo.triangulate, mu, cov, samples, seed, block, n_groups=8)
    N = len(depths)
    gauss, valid = {}, {}
    for name in methods:
        fn, needs = PROPAGATORS[name]
        m, C = np.full((N, 3), np.nan), np.full((N, 3, 3), np.nan)
        failure = np.full(N, "", dtype=object)
        # a method may be undefined at far points: those are isolated and marked, the rest kept
        propagate_points(fn, stereo, mu, cov, np.arange(N), {k: getattr(stereo, k) for k in needs}, np.arange(N),
                         m, C, np.empty(N), failure, name)
        ok = failure == ""
        m[~ok], C[~ok] = res.mean[~ok], res.cov[~ok]  # placeholders for the batched metrics; masked below
        gauss[name], valid[name] = (m, C), ok
    diag = mc.sample_diagnostics(stereo.triangulate, mu, cov, samples, seed, block, samples, gauss, level=level)
    rows = []
    for name in methods:
        met = metrics_with_uncertainty(*gauss[name], res)
        n = diag["n"]
        c = diag["coverage"][name]
        rows.append(pd.DataFrame({
            "method": name, "variant": "default", "depth_m": depths, "d_over_sigma_d": stereo.disparity(mu) / stereo.sigma_disparity(cov),
            "kl_mc_method_nats": np.where(valid[name], met["kl_mc_method_nats"], np.nan),
            "kl_mc_method_nats_se": met["kl_mc_method_nats_se"], "coverage": np.where(valid[name], c, np.nan),
            "coverage_se": np.sqrt(c * (1 - c) / n), "method_valid": valid[name],
            "moments_unstable": res.depth_variance_unstable(),
        }))
    return pd.concat(rows, ignore_index=True)


def advise(focal_px: float, baseline_m: float, sigma_px: float, corr_u: float = 0.0, methods=None,
           samples: int = 200_000, coverage_min: float = 0.9, kl_max: float = 0.05, level: float = 0.95,
           seed: int = 1) -> pd.DataFrame:
    """Per method: the largest trusted depth (metres) with its MC interval, and a boundary check.

    Raises
    ------
    ValueError
        For impossible inputs (non-positive focal length, baseline or noise; |corr_u| >= 1;
        unknown method; too few samples).
    """
    for flag, v in (("--focal-px", focal_px), ("--baseline-m", baseline_m), ("--sigma-px", sigma_px)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{flag} must be a finite number > 0, got {v!r}")
    stereo = RectifiedStereo(focal_px, baseline_m, 0.0, 0.0)
    if not -1 < corr_u < 1:
        raise ValueError(f"--corr-u must lie in (-1, 1), got {corr_u!r}")
    methods = list(methods or PROPAGATORS)
    unknown = [m for m in methods if m not in PROPAGATORS]
    if unknown:
        raise ValueError(f"unknown method(s) {unknown}; known: {sorted(PROPAGATORS)}")
    if samples < 8 * 8192:
        raise ValueError(f"--samples must be at least {8 * 8192} (8 jackknife groups of 8192), got {samples}")
    sd = sigma_px * np.sqrt(2 * (1 - corr_u))
    fb = focal_px * baseline_m
    ratios = np.geomspace(60.0, 3.0, 14)
    sweep = _score(stereo, fb / (ratios * sd), sigma_px, corr_u, methods, samples, seed, level)
    thr = trust_thresholds(sweep, coverage_min, kl_max)
    out = []
    for name in methods:
        t = thr[thr["method"] == name].set_index("criterion")
        binding = t["threshold"].idxmax()  # the criterion that fails first
        tt = t.loc[binding]
        z = fb / (tt["threshold"] * sd)
        check = _score(stereo, np.array([z]), sigma_px, corr_u, [name], samples, seed + 1, level).iloc[0]
        out.append({"method": name, "max_depth_m": z, "max_depth_low_m": fb / (tt["threshold_high"] * sd),
                    "max_depth_high_m": fb / (tt["threshold_low"] * sd), "d_over_sigma_d_min": tt["threshold"],
                    "binding_criterion": binding, "status": tt["status"],
                    "check_coverage": check["coverage"], "check_kl_nats": check["kl_mc_method_nats"]})
    return pd.DataFrame(out)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m stereo_uq", description="stereo-uq command line")
    sub = ap.add_subparsers(dest="command", required=True)
    a = sub.add_parser("advise", help="depth range in which each propagator is trustworthy for a rectified rig")
    a.add_argument("--focal-px", type=float, required=True, help="focal length, pixels")
    a.add_argument("--baseline-m", type=float, required=True, help="baseline, metres")
    a.add_argument("--sigma-px", type=float, required=True, help="pixel noise standard deviation, pixels")
    a.add_argument("--corr-u", type=float, default=0.0, help="correlation of uL and uR noise (default 0)")
    a.add_argument("--methods", nargs="+", default=None, help=f"subset of {sorted(PROPAGATORS)}")
    a.add_argument("--samples", type=int, default=200_000, help="MC samples per point of the quick sweep")
    a.add_argument("--coverage-min", type=float, default=0.9, help="trusted while coverage >= this")
    a.add_argument("--kl-max", type=float, default=0.05, help="... and KL(MC || method) <= this (nats)")
    args = ap.parse_args(argv)
    from .perf import tune_allocator

    tune_allocator()
    try:
        df = advise(args.focal_px, args.baseline_m, args.sigma_px, args.corr_u, args.methods, args.samples,
                    args.coverage_min, args.kl_max)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    sd = args.sigma_px * np.sqrt(2 * (1 - args.corr_u))
    print(f"rig f = {args.focal_px:g} px, b = {args.baseline_m:g} m, sigma = {args.sigma_px:g} px "
          f"(sigma_d = {sd:.3g} px); trusted while coverage >= {args.coverage_min} and KL <= {args.kl_max} nats")
    for r in df.itertuples():
        if r.status == "trusted over the whole range":
            text = f"trusted over the whole range tested (to {r.max_depth_m:.1f} m, d/sigma_d = {r.d_over_sigma_d_min:.2g})"
        elif r.status == "not trusted anywhere in the range":
            text = f"not trusted even at {r.max_depth_m:.1f} m (d/sigma_d = {r.d_over_sigma_d_min:.2g})"
        else:
            why = ("MC moments unstable beyond: an upper bound" if r.status.startswith("limited")
                   else f"limited by {r.binding_criterion}")
            text = (f"trusted up to {r.max_depth_m:.1f} m [{r.max_depth_low_m:.1f}, {r.max_depth_high_m:.1f}] "
                    f"(d/sigma_d >= {r.d_over_sigma_d_min:.2g}, {why})")
        print(f"  {r.method:14s} {text}; boundary check: coverage {r.check_coverage:.3f}, KL {r.check_kl_nats:.3g} nats")
    return 0
