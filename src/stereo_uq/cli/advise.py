"""``stereo-uq advise`` (``python -m stereo_uq advise``): the depth range in which each propagator is
trustworthy for a user's rig, from the library's :mod:`stereo_uq.trust.advice`; what it prints is
:mod:`stereo_uq.cli.advise_report`."""

from __future__ import annotations

import argparse
import logging
import sys
import textwrap

import numpy as np
import pandas as pd

from stereo_uq.cli import noise as noisecli
from stereo_uq.cli.advise_report import _depth_cell, report_lines
from stereo_uq.core.perf import tune_allocator
from stereo_uq.evaluation.thresholds import CROSSED, DEFAULT_LIMITS
from stereo_uq.geometry.calibration_files import read_calibration, read_rig_covariance
from stereo_uq.geometry.estimand import DEFAULT_D_MIN_PX, sigma_disparity_px
from stereo_uq.geometry.noise import NoiseModel
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.propagation.registry import METHODS
from stereo_uq.trust.advice import _checked_inputs, advise, looked_up, lookup_applies
from stereo_uq.trust.verify import verify_lookup
from stereo_uq.trust.curve_keys import lateral_at
from stereo_uq.trust.curves import calibrated_key, curves_code_note, shipped_frame

__all__ = ["add_parser", "run", "CRITERIA_HELP", "CALIBRATION_FLAGS"]

#: advise's calibration flags: (flag, key of noise.calibration, what it is).
CALIBRATION_FLAGS = (("--sigma-focal-px", "sigma_focal_px", "focal length, pixels"),
                     ("--sigma-baseline-m", "sigma_baseline_m", "baseline, metres"),
                     ("--sigma-cx-px", "sigma_cx_px", "principal point cx, pixels"),
                     ("--sigma-cy-px", "sigma_cy_px", "principal point cy, pixels"),
                     ("--sigma-yaw-deg", "sigma_yaw_deg", "relative yaw of the right camera, degrees"),
                     ("--sigma-pitch-deg", "sigma_pitch_deg", "relative pitch of the right camera, degrees"))


def _noise_of(args):
    """The pixel noise model of advise's flags (errors name the flag)."""
    try:
        return NoiseModel(args.noise_model, args.dof, args.outlier_fraction, args.outlier_scale)
    except ValueError as exc:
        raise ValueError(str(exc).replace("noise.dof", "--dof").replace("noise.outlier_fraction", "--outlier-fraction")
                         .replace("noise.outlier_scale", "--outlier-scale")) from None


def _calibration_of(args):
    """The calibration sigmas of advise's flags, each checked with an error naming its flag."""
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
    "for the verdict. inverse_depth is linearised propagation into (X/Z, Y/Z, 1/Z), exact for a rectified rig under "
    "Gaussian pixel noise."
)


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


def add_parser(sub) -> None:
    """The ``advise`` subcommand's arguments."""
    probability = _probability_arg
    a = sub.add_parser("advise", help="depth range in which each propagator is trustworthy for a rectified rig",
                       description="The depth range in which each propagator is trustworthy for a rectified rig. "
                       + CRITERIA_HELP)
    a.add_argument("--calibration", nargs="+", metavar="FILE", default=None,
                   help="read the rectified rig from a calibration file: KITTI calib.txt or calib_cam_to_cam.txt, "
                        "OpenCV FileStorage YAML with P1 and P2, or the left and right ROS CameraInfo YAML files "
                        "(instead of --focal-px and --baseline-m). An OpenCV file's rig_covariance (stereo-uq "
                        "calibrate's, correlations included) or stdDeviationsIntrinsics gives the calibration sigmas "
                        "where no --sigma-* flag does")
    a.add_argument("--cameras", nargs=2, type=int, default=[0, 1], metavar=("LEFT", "RIGHT"),
                   help="the camera pair of a KITTI file (default 0 1; 2 3 for the colour pair)")
    a.add_argument("--focal-px", type=float, default=None, help="focal length, pixels")
    a.add_argument("--baseline-m", type=float, default=None, help="baseline, metres")
    a.add_argument("--sigma-px", type=float, default=None,
                   help="pixel noise scale, pixels: the standard deviation of Gaussian noise; for student_t the "
                        "standard deviation is sqrt(dof / (dof - 2)) times it, for contaminated "
                        "sqrt(1 - f + f k^2) times it (f --outlier-fraction, k --outlier-scale)")
    a.add_argument("--sigma-from", metavar="SOURCE", default=None,
                   help="take --sigma-px from a measurement of a matcher's noise (python -m stereo_uq noise): its "
                        "recommended, screened sigma, which assumes that matches near depth edges are dropped; the "
                        "pipeline's results/realdata/screening.parquet, a Middlebury folder or skimage_motorcycle")
    a.add_argument("--corr-u", type=float, default=0.0, help="correlation of uL and uR noise (default 0)")
    a.add_argument("--noise-model", choices=["gaussian", "student_t", "contaminated"], default="gaussian",
                   help="pixel noise distribution, --sigma-px its scale (default gaussian); the shipped curves hold "
                        "Student-t with 3 dof and a 10 %% contamination by outliers x10; other parameters take a "
                        "quick Monte Carlo sweep under that model")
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
                   help="check the answer looked up in the shipped curves with a fresh Monte Carlo run on this rig at "
                        "each method's boundary (a few seconds; with calibration sigmas up to a few minutes: the "
                        "ensemble's density at every sample, enough samples to resolve the printed interval)")
    for flag, key, what in CALIBRATION_FLAGS:
        a.add_argument(flag, type=float, default=0.0, dest=key,
                       help=f"one-sigma uncertainty of the rig's {what} (default 0: an exactly known rig); any non-zero "
                            "value puts the calibration uncertainty into the covariances judged: looked up in the "
                            "calibrated curves within their bounds, beyond them a quick Monte Carlo sweep that draws "
                            "a rig for every sample (advise says which)")
    a.add_argument("--axis-offset", type=float, default=0.0, metavar="A",
                   help="the point's a = (u_R - cx) / f in the right image (default 0: on the axis). The yaw's "
                        "offset f (1 + a^2) psi and the focal length's lateral error depend on it; --verify and a "
                        "sweep put their points there. With a yaw or focal sigma advise prints |a| = 0.5 and 0.8 too")
    a.add_argument("--d-min-px", type=float, default=DEFAULT_D_MIN_PX,
                   help=f"the estimand: disparities <= this are outside the matcher's range (default {DEFAULT_D_MIN_PX})")


def _rig_and_sigma(args) -> None:
    """Fill ``args.focal_px``, ``args.baseline_m`` (from a calibration file) and ``args.sigma_px`` (from a
    measurement), with errors naming the flags."""
    if args.calibration:
        if args.focal_px is not None or args.baseline_m is not None:
            raise ValueError("give either --calibration or --focal-px and --baseline-m, not both")
        cal = read_calibration(args.calibration, tuple(args.cameras))
        args.focal_px, args.baseline_m = cal.stereo.focal_px, cal.stereo.baseline_m
        print(f"rig read: {cal.describe()}", flush=True)
        if cal.format == "opencv":  # stereo-uq calibrate's rig_covariance, or OpenCV's stdDeviationsIntrinsics
            args.file_covariance = read_rig_covariance(args.calibration[0])
    elif args.focal_px is None or args.baseline_m is None:
        raise ValueError("give --calibration FILE, or both --focal-px and --baseline-m")
    if (args.sigma_px is None) == (args.sigma_from is None):
        raise ValueError("give either --sigma-px or --sigma-from SOURCE")
    if args.sigma_from is not None:
        if args.noise_model != "gaussian":
            raise ValueError(f"--sigma-from measures a Gaussian sigma, not the scale of --noise-model "
                             f"{args.noise_model} (whose tails are its own parameters): give --sigma-px, the model's "
                             "scale, with its parameters, or drop --noise-model")
        args.sigma_px, what = noisecli.sigma_from(args.sigma_from)
        print(f"sigma_px = {args.sigma_px:.3f} px, {what}", flush=True)


def _file_calibration(args, flags: CalibrationSigmas) -> CalibrationSigmas:
    """The calibration sigmas: the --sigma-* flags where any is given, else the covariance the --calibration file
    carries (correlations included), else none."""
    cov, source = args.file_covariance
    if cov is None:
        return flags
    if flags.any:
        print(f"calibration sigmas from the --sigma-* flags; the file's covariance ({source}) is not used", flush=True)
        return flags
    cal = CalibrationSigmas.from_covariance(cov, f"rig_covariance of {args.calibration[0]}")
    print(f"calibration sigmas read: {cal.describe()} (from {source})", flush=True)
    return cal


def _answer(args, cal, noise, on_axis) -> pd.DataFrame:
    """The verdict table: looked up in the shipped curves, or from a quick sweep (``--verify``, or where the
    curves do not apply); ``cal`` the sigmas as an on-axis point meets them at ``--axis-offset`` (the lookup's),
    ``on_axis`` as given (a Monte Carlo's, whose points sit at the offset)."""
    methods, d_min = _checked_inputs(args.focal_px, args.baseline_m, args.sigma_px, args.corr_u, args.methods,
                                     args.d_min_px)
    off = _lateral(args, cal, args.axis_offset)
    why = lookup_applies(args.corr_u, args.coverage_level, d_min, sigma_disparity_px(args.sigma_px, args.corr_u),
                         cal, noise.key, args.focal_px, args.baseline_m, args.coverage_min, off_axis=off)
    if not noise.is_gaussian and cal.any:
        raise ValueError(f"--noise-model {args.noise_model} with calibration sigmas: calibration uncertainty is drawn "
                         "with Gaussian pixel noise only")
    if not noise.is_gaussian:
        print(f"pixel noise: {noise.describe()} of scale {args.sigma_px:g} px (d/sigma_d by the scale)", flush=True)
    if why:
        print(f"outside the shipped curves ({why}): a quick Monte Carlo sweep on this rig instead"
              + (f", its points at a = {args.axis_offset:g} in the right image" if args.axis_offset else ""), flush=True)
        df, _ = advise(args.focal_px, args.baseline_m, args.sigma_px, args.corr_u, methods, args.samples,
                       args.coverage_min, args.hellinger_max, args.kl_max, level=args.coverage_level, d_min_px=d_min,
                       calibration=on_axis, noise=noise, axis_offset=args.axis_offset)
        return df
    note = curves_code_note()  # the answer is the shipped curves': say if other code measured them
    if note:
        print(f"warning: {note}", file=sys.stderr, flush=True)
    if args.verify:
        if args.axis_offset:
            print(f"--verify's Monte Carlo draws its points at a = {args.axis_offset:g} in the right image, where the "
                  "yaw and the focal length act as they do there", flush=True)
        df = verify_lookup(args.focal_px, args.baseline_m, args.sigma_px, methods, args.coverage_min,
                           args.hellinger_max, args.coverage_level, args.corr_u, noise, args.samples,
                           d_min_px=d_min, kl_max=args.kl_max, calibration=on_axis, axis_offset=args.axis_offset)[0]
    else:
        df = looked_up(args.focal_px, args.baseline_m, args.sigma_px, methods, args.coverage_min, args.hellinger_max,
                       args.coverage_level, args.corr_u, noise.key, calibration=cal, off_axis=off)[0]
    if cal.any:  # which calibrated curves answered (report_lines says so)
        df.attrs["calibrated_curves"] = calibrated_key(shipped_frame(), cal, args.focal_px, args.baseline_m,
                                                       sigma_disparity_px(args.sigma_px, args.corr_u))
    return df


def run(args) -> int:
    """``advise``: print the verdict; 2 with one line naming the flag on bad input."""
    tune_allocator()
    # where a method is undefined on the sweep its row says so; per-point warnings are for pipeline logs
    logging.getLogger("stereo_uq").setLevel(logging.ERROR)
    try:
        args.file_covariance = (None, "")
        _rig_and_sigma(args)
        cal = _file_calibration(args, _calibration_of(args))
        if not np.isfinite(args.axis_offset):
            raise ValueError(f"--axis-offset must be a finite number, got {args.axis_offset!r}")
        on_axis = cal
        cal = cal.off_axis(args.axis_offset)
        noise = _noise_of(args)
        df = _answer(args, cal, noise, on_axis)
        beside = _pixel_only(args, df) if cal.any else None
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    sd = sigma_disparity_px(args.sigma_px, args.corr_u)
    varies = on_axis.sigma_yaw_deg > 0 or on_axis.sigma_focal_px > 0  # what acts differently off the axis
    if varies:
        where = "on the optical axis (a = 0)" if args.axis_offset == 0 else f"at a = (u_R - cx) / f = {args.axis_offset:g}"
        if args.axis_offset and on_axis.sigma_yaw_deg > 0:
            where += (f": the yaw sigma x {1 + args.axis_offset ** 2:.3g}, {on_axis.sigma_yaw_deg:g} -> "
                      f"{cal.sigma_yaw_deg:.4g} deg")
        if _lateral(args, on_axis, args.axis_offset):
            where += ("; the focal length's error a lateral one there: the more cautious of the on- and off-axis "
                      "scale sets")
        print(textwrap.fill(f"the table is for a point {where}", 97, subsequent_indent="  "))
    for line in report_lines(df, args.focal_px, args.baseline_m, args.sigma_px, sd, args.d_min_px,
                             args.coverage_min, args.hellinger_max, args.coverage_level, cal, noise, beside):
        print(line)
    if varies and args.axis_offset == 0 and not args.verify:
        for line in _off_axis_lines(args, on_axis, list(df["method"]), noise):
            print(line)
    return 0


#: The normalised image coordinates |a| = |u_R - cx| / f at which advise adds the depths (yaw and focal-length sigmas).
OFF_AXIS = (0.5, 0.8)


def _lateral(args, cal: CalibrationSigmas, a: float) -> bool:
    """Whether, at ``a = (u_R - cx) / f``, the focal length's error is a lateral error the on-axis curves do not hold
    (:data:`~stereo_uq.trust.curves.LATERAL_ON_AXIS`)."""
    return lateral_at(a, cal.sigma_focal_px, args.sigma_px, args.corr_u)


def _off_axis_lines(args, cal: CalibrationSigmas, methods, noise) -> list[str]:
    """Each method's depth at |a| = 0.5 and 0.8, looked up at the off-axis yaw ratio and, with a focal-length sigma,
    in the more cautious of the on- and off-axis scale sets, where the curves hold them."""
    sd = sigma_disparity_px(args.sigma_px, args.corr_u)
    why = (["the yaw's disparity offset grows as f (1 + a^2) psi, a = (u_R - cx) / f (looked up at the off-axis yaw "
            "ratio)"] if cal.sigma_yaw_deg > 0 else []) + (
        ["the focal length's error is a lateral one (the more cautious of the on- and off-axis scale sets)"]
        if cal.sigma_focal_px > 0 else [])
    out = textwrap.wrap("off the axis " + "; ".join(why) + ": max depth [m] [interval] (--axis-offset A: one point's "
                        "whole table):", 97, subsequent_indent="  ") + [
           f"  {'method':<14} " + " ".join(f"{'|a| = ' + format(a, 'g'):>24}" for a in OFF_AXIS)]
    cols, notes = [], []
    for a in OFF_AXIS:
        c, off = cal.off_axis(a), _lateral(args, cal, a)
        why = lookup_applies(args.corr_u, args.coverage_level, args.d_min_px, sd, c, noise.key, args.focal_px,
                             args.baseline_m, args.coverage_min, off_axis=off)
        if why:
            cols.append(None)
            notes.append(f"  |a| = {a:g}: beyond the shipped curves ({why}); --axis-offset {a:g} runs its sweep")
            continue
        v = looked_up(args.focal_px, args.baseline_m, args.sigma_px, methods, args.coverage_min, args.hellinger_max,
                      args.coverage_level, args.corr_u, noise.key, calibration=c, off_axis=off)[0].set_index("method")
        cols.append(v)
    for m in methods:
        cells = []
        for v in cols:
            if v is None:
                cells.append(f"{'(sweep)':>24}")
            elif v.loc[m, "status"] != CROSSED:  # undefined, trusted nowhere or over the whole range: no interval
                cells.append(_depth_cell(v.loc[m, "status"], v.loc[m, "max_depth_m"], unit="").rjust(24))
            else:
                cells.append(f"{v.loc[m, 'max_depth_m']:.4g} [{v.loc[m, 'max_depth_low_m']:.4g}, "
                             f"{v.loc[m, 'max_depth_high_m']:.4g}]".rjust(24))
        out.append(f"  {m:<14} " + " ".join(cells))
    return out + [textwrap.fill(n, 97, subsequent_indent="    ") for n in notes]


def _pixel_only(args, df: pd.DataFrame):
    """The pixel-noise-only answer beside a calibrated one (per method its ``max_depth_m`` and ``status``), under the
    same criteria, looked up where the curves apply (else None), so that a reader compares like with like."""
    methods = list(df["method"])
    sd = sigma_disparity_px(args.sigma_px, args.corr_u)
    if lookup_applies(args.corr_u, args.coverage_level, args.d_min_px, sd):
        return None
    return looked_up(args.focal_px, args.baseline_m, args.sigma_px, methods, args.coverage_min, args.hellinger_max,
                     args.coverage_level, args.corr_u)[0].set_index("method")[["max_depth_m", "status"]]
