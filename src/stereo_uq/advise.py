"""``python -m stereo_uq advise``: the depth range in which each propagator is trustworthy for a user's rig.

For the given rectified rig and pixel noise, a quick sweep over d / sigma_d (a
point on the optical axis at each depth) runs the pipeline's own stages in
memory (:mod:`stereo_uq.pipeline`: scene, Monte Carlo on the declared estimand
``d > d_min``, propagation, metrics), so the verdict uses exactly the chapter's
criteria (:mod:`stereo_uq.regime`):

- trusted while the method's ellipsoid covers at least ``coverage_min`` of the
  samples **and** the Hellinger distance between the exact distribution and its
  Gaussian is at most ``hellinger_max`` (both exist at every point);
- ``KL(MC || method)`` on the estimand is reported, not used for the verdict.

The binding threshold ``t`` becomes a maximum depth ``Z* = f b / (t sigma_d)``;
a second, independent Monte Carlo run (another seed) at ``Z*`` checks the
boundary: the binding criterion must sit at its limit and the other criterion
within its limit, each within 3 combined standard errors.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
import pandas as pd

from .estimand import DEFAULT_D_MIN_PX, check_d_min, sigma_disparity_px
from .regime import CRITERIA, CROSSED, DEFAULT_LIMITS, ENSEMBLE_CRITERIA, NOWHERE, TRUST_CRITERIA, trust_thresholds
from .sweeps import SWEEP_BLOCK as _BLOCK
from .sweeps import SWEEP_GROUPS as _GROUPS
from .sweeps import sweep
from . import noisecli
from .advisereport import report_lines

__all__ = ["advise", "looked_up", "lookup_applies", "report_lines", "main", "CRITERIA_HELP", "CALIBRATION_FLAGS"]

#: advise's calibration flags: (flag, key of noise.calibration, what it is).
CALIBRATION_FLAGS = (("--sigma-focal-px", "sigma_focal_px", "focal length, pixels"),
                     ("--sigma-baseline-m", "sigma_baseline_m", "baseline, metres"),
                     ("--sigma-cx-px", "sigma_cx_px", "principal point cx, pixels"),
                     ("--sigma-cy-px", "sigma_cy_px", "principal point cy, pixels"),
                     ("--sigma-yaw-deg", "sigma_yaw_deg", "relative yaw of the right camera, degrees"),
                     ("--sigma-pitch-deg", "sigma_pitch_deg", "relative pitch of the right camera, degrees"))


def _noise_of(args):
    """The pixel noise model of advise's flags (errors name the flag)."""
    from .noise import NoiseModel

    try:
        return NoiseModel(args.noise_model, args.dof, args.outlier_fraction, args.outlier_scale)
    except ValueError as exc:
        raise ValueError(str(exc).replace("noise.dof", "--dof").replace("noise.outlier_fraction", "--outlier-fraction")
                         .replace("noise.outlier_scale", "--outlier-scale")) from None


def _calibration_of(args):
    """The calibration sigmas of advise's flags, each checked with an error naming its flag."""
    from .calibration_uq import CalibrationSigmas

    for flag, key, _ in CALIBRATION_FLAGS:
        v = getattr(args, key)
        if not (np.isfinite(v) and v >= 0):
            raise ValueError(f"{flag} must be a finite number >= 0, got {v!r}")
    return CalibrationSigmas(**{key: getattr(args, key) for _, key, _ in CALIBRATION_FLAGS})

CRITERIA_HELP = (
    "A method is trusted at a depth while (1) its 95 % ellipsoid covers at least --coverage-min of the Monte Carlo "
    "samples and (2) the Hellinger distance between the exact distribution of the triangulated point and the "
    "method's Gaussian is at most --hellinger-max. Both exist at every depth. KL(MC || method) on the declared "
    "estimand (the point conditioned on disparity d > --d-min-px, the matcher's valid range) is reported, not used "
    "for the verdict. inverse_depth is linearised propagation into (X/Z, Y/Z, 1/Z), exact for a rectified rig."
)


def _tolerance(tol: float) -> str:
    """`` (+- t)`` with two significant digits; nothing where the tolerance is 0 (an exact value)."""
    return f" (+- {tol:.2g})" if tol > 0 else ""


def _check(row: pd.Series, limits: dict, binding: str | None, status: str,
           criteria=TRUST_CRITERIA) -> tuple[bool, str]:
    """Does an independent point at the boundary agree with the verdict? ``(ok, what was compared)``."""
    notes, ok = [], True
    for crit in (c for c in TRUST_CRITERIA if c in criteria):
        col, se, bad, _ = CRITERIA[crit]
        v, s, lim = float(row[col]), float(row[se]), limits[crit]
        tol = 3 * np.sqrt(2) * s  # the sweep's point and the check have the same sample size
        pm = _tolerance(tol)
        if crit == binding and status == CROSSED:
            good = abs(v - lim) <= tol
            notes.append(f"{crit} {v:.3g} at its limit {lim:g}{pm}")
        elif status == NOWHERE:
            good = (v < lim + tol) if bad == "below" else (v > lim - tol)
            notes.append(f"{crit} {v:.3g} fails its limit {lim:g}{pm}")
        else:
            good = (v >= lim - tol) if bad == "below" else (v <= lim + tol)
            notes.append(f"{crit} {v:.3g} within its limit {lim:g}{pm}")
        ok &= bool(good) and bool(row["method_valid"])
    return ok, "; ".join(notes)


def _checked_inputs(focal_px, baseline_m, sigma_px, corr_u, methods, d_min_px) -> tuple[list, float]:
    """The rig, noise, methods and estimand of a question, checked with errors naming the flags;
    ``(methods, d_min_px)``."""
    from .pipeline import METHODS

    for flag, v in (("--focal-px", focal_px), ("--baseline-m", baseline_m), ("--sigma-px", sigma_px)):
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{flag} must be a finite number > 0, got {v!r}")
    if not -1 < corr_u < 1:
        raise ValueError(f"--corr-u must lie in (-1, 1), got {corr_u!r}")
    methods = list(methods or METHODS)
    unknown = [m for m in methods if m not in METHODS]
    if unknown:
        raise ValueError(f"unknown method(s) {unknown}; known: {sorted(METHODS)}")
    return methods, check_d_min(d_min_px, "--d-min-px")


def lookup_applies(corr_u: float, level: float, d_min_px: float, sigma_d: float, calibration=None,
                   noise_model: str = "gaussian") -> str:
    """Why the shipped curves cannot answer (an empty string where they can)."""
    from .calibration_uq import CalibrationSigmas
    from .curves import corr_u_range, shipped_curves
    from .regime import CURVE_LEVELS

    cal = CalibrationSigmas.from_mapping(calibration)
    if cal.any:
        return f"calibration uncertainty ({cal.describe()}): the curves are for pixel noise alone"
    curves = shipped_curves()[0]
    if noise_model not in set(curves["noise_model"]):
        return f"noise model {noise_model}: the curves hold {sorted(set(curves['noise_model']))}"
    lo, hi = corr_u_range(curves, noise_model)
    if not lo - 1e-12 <= corr_u <= hi + 1e-12:
        return f"--corr-u {corr_u:g}: the curves of {noise_model} hold corr_u in [{lo:g}, {hi:g}]"
    if not any(abs(level - v) < 1e-9 for v in CURVE_LEVELS):
        return f"level {level:g}: the curves hold the levels {list(CURVE_LEVELS)}"
    if d_min_px / sigma_d > 1:
        return (f"d_min / sigma_d = {d_min_px / sigma_d:.3g} > 1: the estimand then removes mass near the "
                "thresholds, and the curves are for d_min well below them")
    return ""


def looked_up(focal_px: float, baseline_m: float, sigma_px: float, methods, coverage_min: float,
              hellinger_max: float, level: float = 0.95, corr_u: float = 0.0,
              noise_model: str = "gaussian") -> tuple[pd.DataFrame, pd.DataFrame, dict]:
    """:func:`advise`'s table from the shipped curves (:mod:`stereo_uq.curves`), without a Monte Carlo run:
    ``(verdict, thresholds, provenance)``; the ``check_*`` columns are empty (``advise --verify`` fills them).
    ``corr_u`` is interpolated between the tabulated correlations; ``noise_model`` is a
    :attr:`stereo_uq.noise.NoiseModel.key` of the table (``sigma_px`` is then the model's scale)."""
    from .curves import lookup_thresholds, shipped_curves

    curves, prov = shipped_curves()
    thr = lookup_thresholds(curves[curves["method"].isin(methods)], coverage_min, hellinger_max, level, corr_u,
                            noise_model)
    sd = sigma_disparity_px(sigma_px, corr_u)
    fb = focal_px * baseline_m
    v = thr[thr["criterion"] == "verdict"].set_index("method")
    out = [{"method": m, "max_depth_m": fb / (v.loc[m, "threshold"] * sd),
            "max_depth_low_m": fb / (v.loc[m, "threshold_high"] * sd),
            "max_depth_high_m": fb / (v.loc[m, "threshold_low"] * sd), "d_over_sigma_d_min": v.loc[m, "threshold"],
            "binding_criterion": v.loc[m, "role"].split(": ", 1)[1], "status": v.loc[m, "status"],
            "check_coverage": np.nan, "check_hellinger": np.nan, "check_kl_nats": np.nan, "check_consistent": None,
            "check_note": ""} for m in methods]
    return pd.DataFrame(out), thr, prov


def advise(focal_px: float, baseline_m: float, sigma_px: float, corr_u: float = 0.0, methods=None,
           samples: int = 200_000, coverage_min: float = DEFAULT_LIMITS["coverage"],
           hellinger_max: float = DEFAULT_LIMITS["hellinger"], kl_max: float = DEFAULT_LIMITS["kl"],
           level: float = 0.95, seed: int = 1, d_min_px: float = DEFAULT_D_MIN_PX, n_ratios: int = 32,
           ratio_range=(60.0, 3.0), calibration=None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Per method: the largest trusted depth (metres) with its interval, and an independent boundary check.

    With ``calibration`` sigmas (:class:`stereo_uq.calibration_uq.CalibrationSigmas` or its mapping) the sweep
    draws a rig for every sample and each method propagates the augmented input (pixels, parameters): the
    covariances judged include the calibration uncertainty. The ensemble has no exact density, so the verdict
    then binds on coverage alone (``hellinger`` columns NaN).

    Returns
    -------
    verdict : pandas.DataFrame
        One row per method: ``max_depth_m`` with ``max_depth_low_m``/``max_depth_high_m``,
        ``d_over_sigma_d_min``, ``binding_criterion``, ``status``, the check's metrics
        (``check_coverage``, ``check_hellinger``, ``check_kl_nats``) and ``check_consistent``.
    thresholds : pandas.DataFrame
        :func:`stereo_uq.regime.trust_thresholds` of the sweep (every criterion).

    Raises
    ------
    ValueError
        For impossible inputs (non-positive focal length, baseline, noise or d_min; |corr_u| >= 1;
        unknown method; too few samples).
    """

    methods, d_min_px = _checked_inputs(focal_px, baseline_m, sigma_px, corr_u, methods, d_min_px)
    if samples < _GROUPS * _BLOCK:
        raise ValueError(f"--samples must be at least {_GROUPS * _BLOCK} ({_GROUPS} jackknife groups of {_BLOCK}), "
                         f"got {samples}")
    from .calibration_uq import CalibrationSigmas

    cal = CalibrationSigmas.from_mapping(calibration)
    limits = {"coverage": coverage_min, "hellinger": hellinger_max, "kl": kl_max}
    criteria = ENSEMBLE_CRITERIA if cal.any else tuple(CRITERIA)
    sd = sigma_disparity_px(sigma_px, corr_u)
    fb = focal_px * baseline_m
    ratios = np.geomspace(*ratio_range, n_ratios)
    kw = dict(calibration=cal)
    metrics = sweep(focal_px, baseline_m, sigma_px, ratios, corr_u, methods, samples, seed, level, d_min_px, **kw)
    thr = trust_thresholds(metrics, limits, criteria=criteria)
    verdict = thr[thr["criterion"] == "verdict"].set_index("method")
    # the independent check: one point per method at its boundary, every method at every point, another seed
    t_star = verdict.loc[methods, "threshold"].to_numpy()
    check = sweep(focal_px, baseline_m, sigma_px, t_star, corr_u, methods, samples, seed + 1, level, d_min_px, **kw)
    out = []
    for j, name in enumerate(methods):
        v = verdict.loc[name]
        binding = v["role"].split(": ", 1)[1]
        row = check[check["method"] == name].iloc[j]
        ok, note = _check(row, limits, binding, v["status"], criteria)
        out.append({"method": name, "max_depth_m": fb / (v["threshold"] * sd),
                    "max_depth_low_m": fb / (v["threshold_high"] * sd), "max_depth_high_m": fb / (v["threshold_low"] * sd),
                    "d_over_sigma_d_min": v["threshold"], "binding_criterion": binding, "status": v["status"],
                    "check_coverage": row["coverage"], "check_hellinger": row["hellinger_exact"],
                    "check_kl_nats": row["kl_mc_method_nats"], "check_consistent": ok, "check_note": note})
    return pd.DataFrame(out), thr


def _probability_arg(flag: str):
    """An argparse type: a number strictly between 0 and 1, else a one-line error naming ``flag``."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"{flag} must be a number in (0, 1), got {text!r}") from None
        if not 0 < v < 1:
            raise argparse.ArgumentTypeError(f"{flag} must lie in (0, 1), got {text}")
        return v

    return parse


def main(argv=None) -> int:
    from .pipeline import METHODS

    ap = argparse.ArgumentParser(prog="python -m stereo_uq", description="stereo-uq command line")
    probability = _probability_arg
    sub = ap.add_subparsers(dest="command", required=True)
    a = sub.add_parser("advise", help="depth range in which each propagator is trustworthy for a rectified rig",
                       description="The depth range in which each propagator is trustworthy for a rectified rig. "
                       + CRITERIA_HELP)
    a.add_argument("--calibration", nargs="+", metavar="FILE", default=None,
                   help="read the rectified rig from a calibration file: KITTI calib.txt or calib_cam_to_cam.txt, "
                        "OpenCV FileStorage YAML with P1 and P2, or the left and right ROS CameraInfo YAML files "
                        "(instead of --focal-px and --baseline-m)")
    a.add_argument("--cameras", nargs=2, type=int, default=[0, 1], metavar=("LEFT", "RIGHT"),
                   help="the camera pair of a KITTI file (default 0 1; 2 3 for the colour pair)")
    a.add_argument("--focal-px", type=float, default=None, help="focal length, pixels")
    a.add_argument("--baseline-m", type=float, default=None, help="baseline, metres")
    a.add_argument("--sigma-px", type=float, default=None, help="pixel noise standard deviation, pixels")
    a.add_argument("--sigma-from", metavar="SOURCE", default=None,
                   help="take --sigma-px from a measurement of a matcher's noise (python -m stereo_uq noise): the "
                        "pipeline's results/realdata/matches.parquet, a Middlebury folder or skimage_motorcycle")
    a.add_argument("--corr-u", type=float, default=0.0, help="correlation of uL and uR noise (default 0)")
    a.add_argument("--noise-model", choices=["gaussian", "student_t", "contaminated"], default="gaussian",
                   help="pixel noise distribution, --sigma-px its scale (default gaussian); the shipped curves hold "
                        "Student-t with 3 dof and a 10 %% contamination by outliers x10; --verify is for Gaussian noise")
    a.add_argument("--dof", type=float, default=3.0, help="degrees of freedom of student_t (default %(default)s)")
    a.add_argument("--outlier-fraction", type=float, default=0.1,
                   help="outlier probability of contaminated (default %(default)s)")
    a.add_argument("--outlier-scale", type=float, default=10.0,
                   help="outlier sigma over --sigma-px of contaminated (default %(default)s)")
    a.add_argument("--methods", nargs="+", default=None, help=f"subset of {sorted(METHODS)}")
    a.add_argument("--samples", type=int, default=200_000, help="MC samples per point of the quick sweep")
    a.add_argument("--coverage-min", type=probability("--coverage-min"), default=DEFAULT_LIMITS["coverage"],
                   help="trusted while coverage >= this (default %(default)s)")
    a.add_argument("--hellinger-max", type=probability("--hellinger-max"), default=DEFAULT_LIMITS["hellinger"],
                   help="... and Hellinger(exact, method) <= this (default %(default)s)")
    a.add_argument("--coverage-level", type=probability("--coverage-level"), default=0.95,
                   help="probability of the ellipsoid whose coverage is tested (default %(default)s; the shipped "
                        "curves hold 0.5, 0.68, 0.8, 0.9, 0.95 and 0.99)")
    a.add_argument("--kl-max", type=float, default=DEFAULT_LIMITS["kl"],
                   help="limit of the reported KL(MC || method), nats (default %(default)s)")
    a.add_argument("--verify", action="store_true",
                   help="run the quick Monte Carlo sweep on this rig and check each boundary independently, instead "
                        "of looking the answer up in the curves shipped with stereo_uq")
    for flag, key, what in CALIBRATION_FLAGS:
        a.add_argument(flag, type=float, default=0.0, dest=key,
                       help=f"one-sigma uncertainty of the rig's {what} (default 0: an exactly known rig); any non-zero "
                            "value puts the calibration uncertainty into the covariances judged (a quick Monte Carlo "
                            "sweep that draws a rig for every sample)")
    a.add_argument("--d-min-px", type=float, default=DEFAULT_D_MIN_PX,
                   help=f"the estimand: disparities <= this are outside the matcher's range (default {DEFAULT_D_MIN_PX})")
    noisecli.add_parser(sub)
    args = ap.parse_args(argv)
    if args.command == "noise":
        return noisecli.run(args)
    import logging

    from .perf import tune_allocator

    tune_allocator()
    # where a method is undefined on the sweep its row says so; per-point warnings are for pipeline logs
    logging.getLogger("stereo_uq").setLevel(logging.ERROR)
    try:
        if args.calibration:
            if args.focal_px is not None or args.baseline_m is not None:
                raise ValueError("give either --calibration or --focal-px and --baseline-m, not both")
            from .calibration import read_calibration

            cal = read_calibration(args.calibration, tuple(args.cameras))
            args.focal_px, args.baseline_m = cal.stereo.focal_px, cal.stereo.baseline_m
            print(f"rig read: {cal.describe()}", flush=True)
        elif args.focal_px is None or args.baseline_m is None:
            raise ValueError("give --calibration FILE, or both --focal-px and --baseline-m")
        if (args.sigma_px is None) == (args.sigma_from is None):
            raise ValueError("give either --sigma-px or --sigma-from SOURCE")
        if args.sigma_from is not None:
            args.sigma_px, what = noisecli.sigma_from(args.sigma_from)
            print(f"sigma_px = {args.sigma_px:.3f} px, {what}", flush=True)
        methods, d_min = _checked_inputs(args.focal_px, args.baseline_m, args.sigma_px, args.corr_u, args.methods,
                                         args.d_min_px)
        cal = _calibration_of(args)
        noise = _noise_of(args)
        why = lookup_applies(args.corr_u, args.coverage_level, d_min, sigma_disparity_px(args.sigma_px, args.corr_u),
                             cal, noise.key)
        if not noise.is_gaussian and (why or args.verify):
            raise ValueError(f"--noise-model {args.noise_model}: " + (why or "--verify runs Gaussian noise only") +
                             "; the Monte Carlo check of advise draws Gaussian noise")
        if not noise.is_gaussian:
            print(f"pixel noise: {noise.describe()} of scale {args.sigma_px:g} px (d/sigma_d by the scale)", flush=True)
        if args.verify or why:
            if why and not args.verify:
                print(f"outside the shipped curves ({why}): a quick Monte Carlo sweep on this rig instead", flush=True)
            df, _ = advise(args.focal_px, args.baseline_m, args.sigma_px, args.corr_u, methods, args.samples,
                           args.coverage_min, args.hellinger_max, args.kl_max, level=args.coverage_level, d_min_px=d_min,
                           calibration=cal)
        else:
            df, _, _ = looked_up(args.focal_px, args.baseline_m, args.sigma_px, methods, args.coverage_min,
                                 args.hellinger_max, args.coverage_level, args.corr_u, noise.key)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    sd = sigma_disparity_px(args.sigma_px, args.corr_u)
    for line in report_lines(df, args.focal_px, args.baseline_m, args.sigma_px, sd, args.d_min_px,
                             args.coverage_min, args.hellinger_max, args.coverage_level, cal):
        print(line)
    return 0
