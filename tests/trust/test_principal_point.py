"""The principal point and the rows at the sigmas of real calibrations (issue 36, item 2): cy and the pitch are row
errors, inert for every method at any size against sigma_d; cx moves X alone at the nominal depth, which the unscented
transform's and cubature's points see: the curves hold twin sets that draw it, and a lookup beyond its bound takes the
more cautious of both, with the span of their intervals."""

import numpy as np
import pytest

from stereo_uq.evaluation.thresholds import TRUST_CRITERIA, trust_thresholds
from stereo_uq.geometry.models import build_model
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.calibrated import CalibrationSigmas, calibrated
from stereo_uq.propagation.methods import method_call
from stereo_uq.trust.curve_measure import inert_added
from stereo_uq.trust.curves import CALIBRATION_BOUNDS, calibrated_key, shipped_frame

F, B, S = 718.856, 0.5372, 0.5  # the KITTI rig, 0.5 px
SD = S * np.sqrt(2)
METHODS = ["linearised", "second_order", "unscented", "cubature", "gauss_hermite"]


def _gaussians(cal, cov_px, n=5, points=((1.0, 0.0, 20.0), (-3.0, 0.0, 45.0))):
    """Every method's ``(mean, cov)`` of on-horizon points under ``cal`` made up to ``n`` inputs."""
    rig = RectifiedStereo(F, B, 600.0, 180.0)
    model = build_model("rectified", F, B, 600.0, 180.0)
    mu = rig.project(np.array(points))
    m_n, mu_n, S_n = calibrated(model, mu, np.broadcast_to(cov_px, (len(mu), 4, 4)).copy(), inert_added(cal, n))
    out = {}
    for name in METHODS:
        fn, func, kw, _ = method_call(m_n, name)
        mean, cov = fn(func, mu_n, S_n, **kw)[:2]
        out[name] = (np.asarray(mean), np.asarray(cov))
    return out


@pytest.mark.parametrize("what", ["cy", "pitch"])
def test_cy_and_the_pitch_are_the_rows_noise_for_every_method(what):
    """cy moves the row average v_bar by delta_cy, the pitch by f phi / 2 (on the horizon, to first order): every
    method's Gaussian with it drawn equals the one of pixel noise whose row sigma absorbs it (sigma_v'^2 = sigma_v^2 +
    2 sigma_cy^2, or + f^2 sigma_phi^2 / 2), at the same input dimension, to 1e-9 (cy; the pitch at 1 deg to 3e-3,
    tan's curvature). A row sigma is exactly irrelevant to the thresholds (an output map of Y; the invariance table
    measures it), so cy and the pitch are too, however large against sigma_d: their bounds (30 sigma_d, 0.25 deg)
    are where the Monte Carlo measured nothing move (CALIBRATION_BOUNDS says why the pitch's is lower)."""
    if what == "cy":
        cal, extra, rtol = {"sigma_cy_px": 20 * SD}, 2 * (20 * SD) ** 2, 1e-9
    else:
        phi = np.radians(1.0)
        cal, extra, rtol = {"sigma_pitch_deg": 1.0}, F**2 * phi**2 / 2, 3e-3
    drawn = _gaussians(cal, np.eye(4) * S**2)
    absorbed = _gaussians({}, np.diag([S**2, S**2 + extra, S**2, S**2 + extra]))  # the same n = 5, an inert cy
    for name in METHODS:
        (m1, c1), (m2, c2) = drawn[name], absorbed[name]
        scale = np.sqrt(np.einsum("...ii->...i", c2))
        assert np.allclose(m1, m2, rtol=0, atol=rtol * scale.max()), name
        assert np.allclose(c1, c2, rtol=rtol, atol=rtol * 1e-6 * np.abs(c2).max()), name


def test_cx_moves_the_sigma_point_methods_only():
    """cx moves X alone at the nominal depth: linearisation, second order and Gauss-Hermite see it as lateral pixel
    noise (their Gaussian equals the one with sigma_cx^2 added to the common part of u_L and u_R, which leaves d
    alone), the unscented transform and cubature do not (their points along cx sit at the nominal depth)."""
    s = 3 * SD
    drawn = _gaussians({"sigma_cx_px": s}, np.eye(4) * S**2)
    common = np.eye(4) * S**2
    common[np.ix_([0, 2], [0, 2])] += s**2
    absorbed = _gaussians({}, common)
    for name in METHODS:
        c = absorbed[name][1]
        same = np.allclose(drawn[name][1], c, rtol=1e-5, atol=1e-6 * np.abs(c).max())  # GH: its rule, 2e-6
        assert same == (name in ("linearised", "second_order", "gauss_hermite")), name


def test_the_calibrated_key_reads_cx_twins_beyond_its_bound_and_bounds_cy_and_the_pitch():
    curves = shipped_frame()
    twins = np.unique(curves["cx_ratio"])
    top = float(twins.max())
    assert top > CALIBRATION_BOUNDS["sigma_cx/sigma_d"]
    inside = calibrated_key(curves, {"sigma_cx_px": 0.2 * SD, "sigma_yaw_deg": 0.01}, F, B, SD)
    assert inside.why == "" and inside.views == ((0.0, False),)
    beyond = calibrated_key(curves, {"sigma_cx_px": 2 * SD, "sigma_yaw_deg": 0.01}, F, B, SD)
    assert beyond.why == "" and beyond.views == ((0.0, False), (top, False)) and beyond.input_dim == 6
    over = calibrated_key(curves, {"sigma_cx_px": 1.5 * top * SD}, F, B, SD)
    assert f"sigma_cx/sigma_d = {1.5 * top:.3g}: the calibrated curves hold it up to {top:g}" in over.why
    assert over.views == ((0.0, False),)
    rows = calibrated_key(curves, {"sigma_cy_px": 25 * SD, "sigma_pitch_deg": 0.95}, F, B, SD)
    assert rows.why == "" and rows.input_dim == 6
    assert "sigma_pitch_deg = 1.2 > 1" in calibrated_key(curves, {"sigma_pitch_deg": 1.2}, F, B, SD).why
    assert "sigma_cy/sigma_d = 40 > 30" in calibrated_key(curves, {"sigma_cy_px": 40 * SD}, F, B, SD).why
    no_twins = curves[curves["cx_ratio"] == 0]
    assert "hold no twin sets" in calibrated_key(no_twins, {"sigma_cx_px": 2 * SD}, F, B, SD).why


def test_a_principal_point_beyond_its_bound_is_answered_inside_its_interval():
    """sigma_cx = sigma_d and 3 sigma_d (the shipped chessboard calibration's 1.56 px is 2.2 sigma_d at 0.5 px), at
    the limits where cx moves the unscented transform and cubature most (coverage 0.8, H 0.3): an independent
    calibrated Monte Carlo on this rig (other seeds and grid) crosses within the looked-up interval, which spans the
    answers of the sets without cx and of the twin sets; the sets without cx alone (the answer within the bound) miss
    it."""
    from stereo_uq.trust.advice import looked_up
    from stereo_uq.trust.sweeps import sweep

    methods = ["unscented", "cubature"]
    limits = {"coverage": 0.8, "hellinger": 0.3}
    within = looked_up(F, B, S, methods, 0.8, 0.3, calibration=CalibrationSigmas(sigma_cx_px=0.2 * SD))[1]
    missed = 0
    for k in (1.0, 3.0):
        cal = CalibrationSigmas(sigma_cx_px=k * SD)
        thr = looked_up(F, B, S, methods, 0.8, 0.3, calibration=cal)[1]
        m = sweep(F, B, S, np.geomspace(5.0, 3.3, 8), methods=methods, samples=131072, seed=11, calibration=cal)
        mc = trust_thresholds(m, limits, criteria=TRUST_CRITERIA)
        for name in methods:
            look = thr[(thr["criterion"] == "verdict") & (thr["method"] == name)].iloc[0]
            r = mc[(mc["criterion"] == "verdict") & (mc["method"] == name)].iloc[0]
            assert r["threshold_low"] <= look["threshold_high"] and look["threshold_low"] <= r["threshold_high"], (
                k, name, r[["threshold", "threshold_low", "threshold_high"]].tolist(),
                look[["threshold", "threshold_low", "threshold_high"]].tolist())
            w = within[(within["criterion"] == "verdict") & (within["method"] == name)].iloc[0]
            missed += not (r["threshold_low"] <= w["threshold_high"] and w["threshold_low"] <= r["threshold_high"])
    assert missed >= 2, missed


def test_the_invariance_tables_rows_find_their_sets_in_every_config():
    """The table regime_invariance's row of every bound at once is measured at the smallest tabulated n that holds
    its parameters (with only n = 5 and 10 tabulated, as in the CI config, 10: a fixed 9 had found no curves there and
    the row, with the chapter's sentence on it, was silently dropped); the other kinds of sets get a tabulated row."""
    from stereo_uq.trust.curve_study import _calibration_bounds, _other_kinds

    curves = shipped_frame()
    for dims, n in (([4, 5, 6, 7, 8, 9, 10], 9), ([4, 5, 10], 10)):
        rows = {r[0]: r for r in _calibration_bounds(curves[np.isin(curves["input_dim"], dims)])}
        assert rows["calibration bounds, f sigma_yaw/sigma_d"][4] == n
    assert {r[0] for r in _other_kinds(curves)} == {"sigma_cx/sigma_d, twin sets", "sigma_b/b for sigma_f/f"}


def test_a_real_calibrations_six_sigmas_are_looked_up_and_agree_with_its_monte_carlo():
    """The shipped chessboard calibration's bootstrap sigmas, independent (the order of results/calibration/
    real_verdict on the CI config: its 640 x 480 rig at 0.3 px; cx 3.2 sigma_d, pitch 0.31 deg, f sigma_yaw / sigma_d
    0.79, scale ratio 0.0034 mostly the baseline's) were beyond the calibrated curves' bounds and swept, the pitch the
    last (its bound was 0.25 deg, now 1 deg: CALIBRATION_BOUNDS). All six are looked up, in four kinds of sets, and an
    independent calibrated Monte Carlo on that rig crosses inside the looked-up interval."""
    from stereo_uq.evaluation.thresholds import DEFAULT_LIMITS
    from stereo_uq.trust.advice import looked_up
    from stereo_uq.trust.sweeps import sweep

    f, b, s = 518.84, 0.08345, 0.3
    cal = CalibrationSigmas(sigma_focal_px=0.98, sigma_baseline_m=0.00023, sigma_cx_px=1.36, sigma_cy_px=0.51,
                            sigma_yaw_deg=0.037, sigma_pitch_deg=0.31)
    key = calibrated_key(shipped_frame(), cal, f, b, s * np.sqrt(2))
    assert key.why == "" and len(key.views) == 4 and key.input_dim == 10
    methods = ["linearised", "unscented"]
    thr = looked_up(f, b, s, methods, 0.9, 0.1, calibration=cal)[1]
    m = sweep(f, b, s, np.geomspace(17.0, 12.5, 7), methods=methods, samples=131072, seed=17, calibration=cal)
    mc = trust_thresholds(m, DEFAULT_LIMITS)
    for name in methods:
        look = thr[(thr["criterion"] == "verdict") & (thr["method"] == name)].iloc[0]
        r = mc[(mc["criterion"] == "verdict") & (mc["method"] == name)].iloc[0]
        assert r["threshold_low"] <= look["threshold_high"] and look["threshold_low"] <= r["threshold_high"], (name, r)
