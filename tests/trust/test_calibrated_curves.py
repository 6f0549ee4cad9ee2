"""The calibrated curves (issue 29, item 4): a calibrated answer looked up like pixel noise, by the yaw ratio
f sigma_psi / sigma_d and the input's dimension n, within bounds for the other rig parameters."""

import logging

import numpy as np
import pytest

from stereo_uq.evaluation.thresholds import WHOLE_RANGE
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.calibrated import CalibrationSigmas, calibrated
from stereo_uq.propagation.methods import method_call
from stereo_uq.propagation.registry import SIGMA_POINT_METHODS
from stereo_uq.trust.curve_study import inert_added, measure_curves
from stereo_uq.trust.curves import CALIBRATION_BOUNDS, calibrated_key, calibrated_scales, shipped_curves

RIG = dict(focal_px=1400.0, baseline_m=0.3, sigma_px=0.5)


def test_inert_parameters_fill_the_input_and_change_no_gaussian_but_the_sigma_point_ones():
    """Inert parameters only add dimensions: linearisation's covariance is that of the yaw alone to 1e-9, while
    the unscented transform's, whose points sit at sqrt(n) sigma, moves."""
    cal = inert_added({"sigma_yaw_deg": 0.01}, 7)
    assert len(cal.active) == 3 and cal.sigma_yaw_deg == 0.01
    assert len(inert_added({}, 10).active) == 6
    with pytest.raises(ValueError, match="input_dim 11"):
        inert_added({}, 11)
    with pytest.raises(ValueError, match="input_dim 5"):
        inert_added({"sigma_yaw_deg": 0.01, "sigma_cx_px": 0.1}, 5)
    rig = RectifiedStereo(700.0, 0.5, 320.0, 240.0)
    from stereo_uq.geometry.models import build_model

    model = build_model("rectified", 700.0, 0.5, 320.0, 240.0)
    mu = rig.project(np.array([[0.3, 0.1, 12.0]]))
    S = np.eye(4)[None] * 0.25
    covs = {}
    for n in (5, 8):
        m_n, mu_n, S_n = calibrated(model, mu, S, inert_added({"sigma_yaw_deg": 0.01}, n))
        for name in ("linearised", "unscented"):
            fn, func, kw, _ = method_call(m_n, name)
            covs[name, n] = fn(func, mu_n, S_n, **kw)[1][0]
    assert np.allclose(covs["linearised", 5], covs["linearised", 8], rtol=1e-9, atol=0)
    assert not np.allclose(covs["unscented", 5], covs["unscented", 8], rtol=1e-3, atol=0)


def test_calibrated_curves_depend_on_n_through_the_sigma_point_methods_only():
    ratios = np.geomspace(30.0, 4.0, 4)
    df = measure_curves(ratios, 8192, 3, input_dims=[5, 8], yaw_ratio=0.3, block_size=8192)
    assert set(df["input_dim"]) == {5, 8} and np.allclose(df["yaw_ratio"], 0.3)
    cols = ["coverage_950", "hellinger_exact"]
    for m, g in df.groupby("method"):
        a, b = (g[g["input_dim"] == n].sort_values("d_over_sigma_d")[cols].to_numpy() for n in (5, 8))
        if m == "gauss_hermite":  # 5**8 nodes: more than the propagator accepts
            assert g.loc[g["input_dim"] == 8, "method_valid"].eq(False).all() and np.isnan(b).all()
        elif m in SIGMA_POINT_METHODS:
            assert not np.allclose(a, b)
        else:
            assert np.array_equal(a, b)
    # without calibration the curves are those of pixel noise alone, to the bit
    plain = measure_curves(ratios, 8192, 3, block_size=8192)
    again = measure_curves(ratios, 8192, 3, block_size=8192, input_dims=[4])
    assert plain.equals(again) and set(plain["input_dim"]) == {4} and (plain["yaw_ratio"] == 0).all()


def test_calibrated_key_says_why_the_curves_cannot_answer():
    curves = shipped_curves()[0]
    f, b, sd = RIG["focal_px"], RIG["baseline_m"], RIG["sigma_px"] * np.sqrt(2)
    yaw = {"sigma_yaw_deg": 0.005}
    key = calibrated_key(curves, yaw, f, b, sd)
    assert key.why == "" and key.input_dim == 5 and key.yaw_ratio == pytest.approx(f * np.radians(0.005) / sd)
    assert key.scale_ratio == 0
    assert "corr_u = 0.3" in calibrated_key(curves, yaw, f, b, sd, corr_u=0.3).why
    assert "the calibrated curves hold it up to" in calibrated_key(curves, {"sigma_yaw_deg": 0.1}, f, b, sd).why
    top = calibrated_scales(curves, 6)[-1]
    both = calibrated_key(curves, {"sigma_focal_px": 0.6 * top * f, "sigma_baseline_m": 0.8 * top * b}, f, b, sd)
    assert both.why == "" and both.scale_ratio == pytest.approx(top) and both.input_dim == 6  # hypot(0.6, 0.8) = 1
    assert both.views == ((0.0, False), (0.0, True))  # a ratio of both: the focal length's sets and the baseline's
    assert calibrated_key(curves, {"sigma_baseline_m": top * b}, f, b, sd).views == ((0.0, True),)
    assert calibrated_key(curves, {"sigma_focal_px": top * f, "sigma_baseline_m": 0.05 * top * b}, f, b,
                          sd).views == ((0.0, False),)  # 0.25 % of the variance: the focal length's alone
    too_wide = calibrated_key(curves, {"sigma_focal_px": 3 * top * f}, f, b, sd).why
    assert f"sqrt((sigma_f/f)^2 + (sigma_b/b)^2) = {3 * top:.3g}: the calibrated curves hold it up to {top:g}" in too_wide
    wide_cx = calibrated_key(curves, {"sigma_cx_px": 2 * CALIBRATION_BOUNDS["sigma_cx/sigma_d"] * sd}, f, b, sd)
    assert wide_cx.why == "" and wide_cx.views == ((0.0, False), (30.0, False))  # and the cx twins
    from stereo_uq.trust.advice import lookup_applies

    assert lookup_applies(0.0, 0.95, 0.25, sd, yaw, focal_px=f, baseline_m=b) == ""
    tight = lookup_applies(0.0, 0.95, 0.25, sd, yaw, focal_px=f, baseline_m=b, coverage_min=0.94)
    assert "coverage_min = 0.94 > 0.9" in tight


def test_a_calibrated_answer_is_looked_up_and_agrees_with_a_calibrated_sweep(capsys):
    """The lookup's thresholds against an independent calibrated Monte Carlo sweep on this rig (the ensemble's
    density, other seeds, another d/sigma_d grid): the two intervals overlap for every method; and the API's first
    calibrated call looks up too."""
    from stereo_uq import triangulate_with_uncertainty
    from stereo_uq.cli.main import main
    from stereo_uq.trust.advice import advise, looked_up

    cal = CalibrationSigmas(sigma_yaw_deg=0.005, sigma_focal_px=1.0)
    methods = ["linearised", "unscented"]
    look, thr_look, _ = looked_up(RIG["focal_px"], RIG["baseline_m"], RIG["sigma_px"], methods, 0.9, 0.1,
                                  calibration=cal)
    logging.getLogger("stereo_uq").setLevel(logging.ERROR)
    _, thr_sweep = advise(RIG["focal_px"], RIG["baseline_m"], RIG["sigma_px"], methods=methods, samples=65536,
                          n_ratios=16, calibration=cal, seed=7)
    v_look = thr_look[thr_look["criterion"] == "verdict"].set_index("method")
    v_sweep = thr_sweep[thr_sweep["criterion"] == "verdict"].set_index("method")
    for m in methods:
        lo = max(v_look.loc[m, "threshold_low"], v_sweep.loc[m, "threshold_low"])
        hi = min(v_look.loc[m, "threshold_high"], v_sweep.loc[m, "threshold_high"])
        assert lo <= hi, (m, v_look.loc[m, ["threshold_low", "threshold_high"]].tolist(),
                          v_sweep.loc[m, ["threshold_low", "threshold_high"]].tolist())
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5", "--sigma-yaw-deg",
                 "0.005", "--sigma-focal-px", "1", "--methods", *methods]) == 0
    out = capsys.readouterr().out
    text = " ".join(out.split())
    assert "outside the shipped curves" not in out and "Looked up in the calibrated curves" in text
    assert "an input of n = 6 (4 pixels, 2 rig parameters;" in text and "to compare like with like" in out
    rig = RectifiedStereo(RIG["focal_px"], RIG["baseline_m"], 640.0, 240.0)
    px = rig.project(np.array([[0.5, 0.2, 10.0], [0.5, 0.2, 150.0]]))
    r = triangulate_with_uncertainty(px, rig, pixel_sigma=0.25, calibration_sigma=cal.as_dict())
    assert "calibrated curves shipped" in r.thresholds_source and "n = 6 inputs" in r.thresholds_source
    depth = look.set_index("method")["max_depth_m"]
    assert r.trusted[0] and not r.trusted[1] and 10 < depth["linearised"] < 150


def test_on_the_axis_the_focal_length_and_the_baseline_act_through_their_scale_ratio_alone():
    """The scale ratio key (issue 36): on the axis f scales the depth and b all of (X, Y, Z) by 1 + their error, and X,
    Y are near 0 there, so f drawn at sigma_f / f = s, b drawn at sigma_b / b = s and both at s / sqrt(2) give the
    same criteria to within the Monte Carlo error of 16384 samples at d / sigma_d 5 to 40 (common random numbers);
    the invariance table resolves their difference with 262144 (5.8 % of a threshold at the chapter's limits)."""
    ratios = np.geomspace(40.0, 5.0, 4)
    s, f, b = 0.02, 718.856, 0.5372  # the curve rig's
    kw = dict(block_size=16384, input_dims=[6])
    f_only = measure_curves(ratios, 16384, 4, calibration={"sigma_focal_px": s * f}, **kw)
    b_only = measure_curves(ratios, 16384, 4, calibration={"sigma_baseline_m": s * b}, **kw)
    split = measure_curves(ratios, 16384, 4, calibration={"sigma_focal_px": s * f / np.sqrt(2),
                                                          "sigma_baseline_m": s * b / np.sqrt(2)}, **kw)
    assert np.allclose(f_only["scale_ratio"], s) and np.allclose(split["scale_ratio"], s)
    for other in (b_only, split):
        for col in ("coverage_950", "hellinger_exact"):
            se = np.hypot(f_only[col + "_se"], other[col + "_se"])
            assert np.all(np.abs(f_only[col] - other[col]) < 4 * se + 2e-3), col


@pytest.mark.parametrize("yaw_deg", [0.01, 0.048, 0.05, 0.056])
def test_inverse_depth_under_a_yaw_is_looked_up_where_its_closed_form_says(yaw_deg):
    """Issue 36: with the yaw a shift of the disparity, the inverse-depth Gaussian is exact but for the estimand's
    truncation, so its Hellinger distance is sqrt(1 - sqrt(K)) with K = Phi((d - d_min) / sqrt(sigma_d^2 +
    (f sigma_yaw)^2)): its threshold in closed form. The lookup (whose K had come from 2048 rig draws, biased by
    1e-3, with a zero-width interval) must hold it in its interval (KITTI rig, 0.5 px)."""
    from scipy.optimize import brentq
    from scipy.stats import norm

    from stereo_uq.trust.advice import looked_up

    f, b, s = 718.856, 0.5372, 0.5
    sd, d_min = s * np.sqrt(2), 0.25
    tot = np.hypot(sd, f * np.radians(yaw_deg))
    k = brentq(lambda k: np.sqrt(1 - np.sqrt(norm.cdf((k * sd - d_min) / tot))) - 0.1, 1.0, 30.0)
    thr = looked_up(f, b, s, ["inverse_depth"], 0.9, 0.1, calibration={"sigma_yaw_deg": yaw_deg})[1]
    v = thr[(thr["criterion"] == "verdict")].iloc[0]
    if k < v["range_min"]:  # nearer than the curves reach: trusted over their whole range
        assert v["status"] == WHOLE_RANGE
        return
    assert v["threshold_low"] <= k <= v["threshold_high"], (k, v[["threshold", "threshold_low", "threshold_high"]])
    assert abs(v["threshold"] - k) < 0.01 * k
