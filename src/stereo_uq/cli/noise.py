"""``python -m stereo_uq noise``: measure a matcher's disparity noise against ground truth.

Layer: apps. Two ways in:

- ``--pair DIR`` (a Middlebury 2014 folder, or ``skimage_motorcycle``): this project's sparse matcher
  (:mod:`stereo_uq.realdata.matching`) on the pair, its errors against the ground truth;
- ``--disparity MINE.pfm --truth disp0.pfm``: your own dense disparity map (any matcher), compared
  pixel by pixel where both are finite (``MINE`` <= 0 counts as no match).

It prints the robust sigma, the tails and the pixel sigma to give a propagator so that its 95 % regions
hold 95 % of the truth (:func:`stereo_uq.realdata.errors.calibrated_sigma_d` over sqrt(2), independent uL and
uR), and the robust one beside it. ``advise --sigma-from`` takes the same measurement.
"""

from __future__ import annotations

import sys

import numpy as np

from stereo_uq.pipeline import store as io
from stereo_uq.realdata.datasets import load_pair, read_disparity, read_occlusion_mask
from stereo_uq.realdata.errors import calibrated_sigma_d, error_statistics, sigma_px_of
from stereo_uq.realdata.matching import MatcherSettings
from stereo_uq.realdata.sanity import disparity_problem
from stereo_uq.realdata.stages import accepted_errors, match_pair

__all__ = ["measure", "add_parser", "run", "sigma_from"]


def _dense_errors(mine_path, truth_path, mask_path=None):
    """Errors, true disparities and (with ``mask_path``) the non-occluded flags where both maps have a value,
    after the sanity checks of :func:`stereo_uq.realdata.sanity.disparity_problem` (a map in another
    convention is refused, naming it). PFM or KITTI 16-bit PNG maps (:func:`read_disparity`)."""
    mine, truth = read_disparity(mine_path), read_disparity(truth_path)
    if mine.shape != truth.shape:
        raise ValueError(f"{mine_path} is {mine.shape[1]} x {mine.shape[0]} px but {truth_path} is "
                         f"{truth.shape[1]} x {truth.shape[0]} px")
    problem = disparity_problem(mine, truth)
    if problem:
        raise ValueError(f"{mine_path} looks like {problem}")
    ok = np.isfinite(mine) & (mine > 0) & np.isfinite(truth)
    if ok.sum() < 10:
        raise ValueError(f"{mine_path}: fewer than 10 pixels with both a disparity and ground truth")
    nonocc = None
    if mask_path is not None:
        labels = read_occlusion_mask(mask_path)
        if labels.shape != truth.shape:
            raise ValueError(f"{mask_path} is {labels.shape[1]} x {labels.shape[0]} px but {truth_path} is "
                             f"{truth.shape[1]} x {truth.shape[0]} px")
        nonocc = (labels == "nonoccluded")[ok]
    return mine[ok] - truth[ok], truth[ok], nonocc


def measure(pair: str | None = None, disparity=None, truth=None, scales=(1,), level: float = 0.95, mask=None) -> dict:
    """The statistics of :func:`stereo_uq.realdata.errors.error_statistics` plus ``sigma_px_calibrated``,
    ``sigma_px_robust`` and ``source``."""
    if (pair is None) == (disparity is None):
        raise ValueError("give either --pair DIR or --disparity MINE.pfm --truth disp0.pfm")
    if pair is not None:
        p = load_pair(pair)
        matches = match_pair(p, scales, MatcherSettings())
        per_scale = []  # errors in different pixel units are never pooled: one set of statistics per scale
        for s in sorted(set(int(k) for k in scales)):
            a = matches[matches["accepted"] & (matches["scale"] == s)]
            e_s = a["error_px"].to_numpy()
            if e_s.size < 10:
                raise ValueError(f"{pair} at 1/{s}: {e_s.size} accepted matches, too few to measure")
            per_scale.append({**_statistics(e_s, a["d_true_px"].to_numpy(), level), "scale": s})
        source = f"{p.describe()}; this project's sparse NCC matcher, {len(matches)} candidates"
        return {**per_scale[0], "per_scale": per_scale, "level": level, "source": source}
    if truth is None:
        raise ValueError("--disparity needs --truth (the ground-truth PFM)")
    e, d_true, nonocc = _dense_errors(disparity, truth, mask)
    out = {**_statistics(e, d_true, level), "level": level, "source": f"{disparity} against {truth}"}
    if nonocc is None:
        out["source"] += " (every pixel with ground truth, occluded ones included: --mask mask0nocc.png separates them)"
    else:
        if nonocc.sum() < 10:
            raise ValueError(f"{mask}: fewer than 10 non-occluded pixels with both a disparity and ground truth")
        out["nonoccluded"] = _statistics(e[nonocc], d_true[nonocc], level)
    return out


def _statistics(e, d_true, level: float) -> dict:
    """:func:`stereo_uq.realdata.errors.error_statistics` of one set of errors, with the calibrated and the robust
    pixel sigma."""
    st, cal = error_statistics(e, d_true), calibrated_sigma_d(e, level)
    return {**st, "sigma_d_calibrated_px": cal, "sigma_px_calibrated": sigma_px_of(cal),
            "sigma_px_robust": sigma_px_of(st["robust_sigma_d_px"])}


def sigma_from(spec: str, level: float = 0.95) -> tuple[float, str]:
    """``(sigma_px, what)`` for ``advise --sigma-from``: a ``realdata_matches`` Parquet file of the pipeline
    (``results/realdata/matches.parquet``), a Middlebury folder or ``skimage_motorcycle``."""
    if spec.endswith(".parquet"):
        matches, _ = io.read_table(spec, "realdata_matches")
        cal = calibrated_sigma_d(accepted_errors(matches, int(matches["scale"].min())), level)
        return sigma_px_of(cal), f"calibrated on {spec}"
    r = measure(pair=spec, level=level)
    return r["sigma_px_calibrated"], f"calibrated on {r['source']}"


def add_parser(sub) -> None:
    n = sub.add_parser("noise", help="measure a matcher's disparity noise against ground truth", description=(
        "Measure a stereo matcher's disparity errors against ground truth: either this project's sparse NCC "
        "matcher on a rectified pair (--pair, a Middlebury 2014 folder or skimage_motorcycle), or your own dense "
        "disparity map (--disparity MINE.pfm --truth disp0.pfm, compared where both are finite). Prints the robust "
        "sigma (1.4826 MAD), the plain standard deviation, the tail fractions, and the pixel sigma to give a "
        "propagator so that its 95 % regions hold 95 % of the truth (advise --sigma-from uses it)."))
    n.add_argument("--pair", metavar="DIR", help="a Middlebury 2014 folder (im0.png, im1.png, disp0.pfm, calib.txt) "
                   "or skimage_motorcycle")
    n.add_argument("--disparity", metavar="MINE", help="your dense disparity map: PFM, or a 16-bit KITTI PNG")
    n.add_argument("--truth", metavar="GT", help="the ground-truth disparity: disp0.pfm / disp0GT.pfm, or a KITTI "
                   "disp_occ_0 / disp_noc_0 PNG")
    n.add_argument("--mask", metavar="mask0nocc.png", help="Middlebury's occlusion mask (255 non-occluded, 128 "
                   "occluded, 0 unknown): statistics for the non-occluded pixels too")
    n.add_argument("--scales", type=int, nargs="+", default=[1], help="down-sampling factors for --pair (default 1)")
    n.add_argument("--level", type=float, default=0.95, help="coverage the calibrated sigma is for (default 0.95)")


def run(args) -> int:
    if not 0 < args.level < 1:
        print(f"error: --level must lie in (0, 1), got {args.level}", file=sys.stderr)
        return 2
    try:
        if args.mask and not args.disparity:
            raise ValueError("--mask goes with --disparity and --truth")
        r = measure(args.pair, args.disparity, args.truth, tuple(args.scales), args.level, args.mask)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    print(f"{r['source']}")
    for st in r.get("per_scale", [r]):
        if "scale" in st:
            print(f"at 1/{st['scale']} (pixels of that scale):")
        _print_statistics(st, args.level)
    if "nonoccluded" in r:
        print("non-occluded pixels only (--mask):")
        _print_statistics(r["nonoccluded"], args.level)
    return 0


def _print_statistics(r: dict, level: float) -> None:
    pct = f"{100 * level:g}"
    print(f"{r['matches']} matches with ground truth; median error {r['median_error_px']:+.3f} px")
    print(f"disparity sigma: robust (1.4826 MAD) {r['robust_sigma_d_px']:.3f} px, plain std {r['std_d_px']:.3f} px")
    print(f"tails: {100 * r['frac_abs_gt_1px']:.1f} % beyond 1 px, {100 * r['frac_abs_gt_3px']:.1f} % beyond 3 px; "
          f"excess kurtosis {r['excess_kurtosis']:.3g} (0 for a Gaussian)")
    print(f"sigma_px to use: {r['sigma_px_calibrated']:.3f} px (the {pct} % quantile of |e| over z, / sqrt(2)); "
          f"the robust sigma_px {r['sigma_px_robust']:.3f} px covers only the core")
