"""Issue 36, item 1: calibrated answers off the optical axis. Yaw's disparity offset is f (1 + a^2) psi at
a = (u_R - c_x) / f, so an off-axis point meets an on-axis yaw 1 + a^2 times larger: checked here against a Monte
Carlo of points that really sit off the axis (sweep(axis_offset=)), which draws the yaw for every sample."""

import warnings

import numpy as np
import pytest

from stereo_uq import RectifiedStereo, triangulate_with_uncertainty
from stereo_uq.cli.main import main
from stereo_uq.evaluation.thresholds import DEFAULT_LIMITS, trust_thresholds
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.trust.advice import looked_up
from stereo_uq.trust.regime_source import yaw_factors
from stereo_uq.trust.sweeps import sweep

F, B, S = 718.856, 0.5372, 0.5  # the KITTI rig of the issue


def _k_interval(cal):
    v = looked_up(F, B, S, ["linearised"], 0.9, 0.1, calibration=cal)[1]
    r = v[(v["criterion"] == "verdict") & (v["method"] == "linearised")].iloc[0]
    return r["threshold_low"], r["threshold_high"]


def test_an_off_axis_monte_carlo_crosses_where_the_off_axis_lookup_says_not_where_the_axis_does():
    """Points at X / Z = 0.8 with a yaw of 0.03 deg: the Monte Carlo's own threshold for linearisation (its
    interval) overlaps the lookup at the off-axis yaw ratio and misses the on-axis lookup's."""
    cal = CalibrationSigmas(sigma_yaw_deg=0.03)
    off = _k_interval(cal.off_axis(0.8))
    axis = _k_interval(cal)
    m = sweep(F, B, S, np.geomspace(24, 9, 10), methods=["linearised"], samples=131072, seed=5, calibration=cal,
              axis_offset=0.8)
    r = trust_thresholds(m, DEFAULT_LIMITS)
    r = r[(r["criterion"] == "verdict") & (r["method"] == "linearised")].iloc[0]
    mc = (r["threshold_low"], r["threshold_high"])
    assert mc[0] <= off[1] and off[0] <= mc[1], (mc, off)  # overlap
    assert axis[1] < mc[0], (axis, mc)  # the on-axis answer is too optimistic there


def test_the_issues_point_is_untrusted_off_the_axis_as_its_monte_carlo_says():
    """The issue's point (26.4, 0, 33) m with a yaw of 0.05 deg: linearisation was returned as trusted (on-axis
    curves) where its Hellinger distance is 0.12; on the axis at the same d / sigma_d it is trusted. Both verdicts
    against a Monte Carlo at that very point."""
    rig = RectifiedStereo(F, B, 607.19, 185.22)
    P = np.array([[26.4, 0.0, 33.0], [0.0, 0.0, 33.0]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = triangulate_with_uncertainty(rig.project(P), rig, pixel_sigma=S, calibration_sigma={"sigma_yaw_deg": 0.05},
                                           method="linearised")
    assert list(res.trusted) == [False, True]
    cal = CalibrationSigmas(sigma_yaw_deg=0.05)
    dsd = res.d_over_sigma_d[0]
    for a, bad in (((26.4 - B) / 33.0, True), (0.0, False)):  # a in the right image
        m = sweep(F, B, S, [dsd], methods=["linearised"], samples=131072, seed=11, calibration=cal, axis_offset=a)
        h, se = m["hellinger_exact"].iloc[0], m["hellinger_exact_se"].iloc[0]
        assert (h > 0.1 + 2 * se) if bad else (h < 0.1 - 2 * se), (a, h, se)


def test_yaw_factors_round_up_and_leave_the_axis_alone():
    rig = RectifiedStereo(F, B, 600.0, 180.0)
    px = np.array([[600.0, 180, 600.0 - 16.5, 180], [600 + 0.5 * F + 16.5, 180, 600 + 0.5 * F, 180],
                   [600 - 0.8 * F, 180, 600 - 0.8 * F - 10, 180]])
    k = yaw_factors(rig, px)
    assert k[0] == 1.0 and k[1] == pytest.approx(1.25) and k[2] >= 1 + ((0.8 * F + 10) / F) ** 2
    assert CalibrationSigmas(sigma_yaw_deg=0.02).off_axis(0.5).sigma_yaw_deg == pytest.approx(0.025)
    assert CalibrationSigmas(sigma_focal_px=1.0).off_axis(0.8).sigma_focal_px == 1.0


def test_advise_says_its_table_is_on_axis_and_gives_the_off_axis_depths(capsys):
    args = ["advise", "--focal-px", str(F), "--baseline-m", str(B), "--sigma-px", str(S), "--sigma-yaw-deg", "0.03",
            "--methods", "linearised"]
    assert main(args) == 0
    out = capsys.readouterr().out
    assert "the table is for a point on the optical axis (a = 0)" in out
    row = [ln for ln in out.splitlines() if ln.strip().startswith("linearised") and "[" in ln][-1]
    v = looked_up(F, B, S, ["linearised"], 0.9, 0.1, calibration=CalibrationSigmas(sigma_yaw_deg=0.03).off_axis(0.8))
    assert f"{v[0]['max_depth_m'].iloc[0]:.4g} [" in row
    assert main(args + ["--axis-offset", "0.8"]) == 0
    out = capsys.readouterr().out
    assert "at a = (u_R - cx) / f = 0.8: the yaw sigma x 1.64, 0.03 -> 0.0492 deg" in out
    assert main(args + ["--axis-offset", "nan"]) == 2


def test_inert_parameters_are_looked_up_in_the_pixel_only_curves_for_methods_that_do_not_depend_on_n():
    """Issue 36, item 2: with no yaw the calibrated Monte Carlo draws no rig and the inert parameters change no
    Gaussian of linearisation, second order or inverse depth: their answer is the pixel-only curves' (which measured
    it with four times the samples), not a smaller run's that missed the truth by 2 sigma; the sigma-point methods
    keep their own n (their points sit at sqrt(n) sigma)."""
    from stereo_uq.propagation.registry import SIGMA_POINT_METHODS

    methods = ["linearised", "second_order", "inverse_depth", "unscented"]
    alone = looked_up(F, B, S, methods, 0.9, 0.1)[0].set_index("method")
    # (the focal length and baseline are keyed by their scale ratio now, not inert: test_calibrated_curves)
    for sig in ({"sigma_cx_px": 0.17}, {"sigma_pitch_deg": 0.028}, {"sigma_cx_px": 0.17, "sigma_cy_px": 0.5}):
        cal = looked_up(F, B, S, methods, 0.9, 0.1, calibration=CalibrationSigmas(**sig))[0].set_index("method")
        for m in methods:
            same = np.allclose(cal.loc[m, ["max_depth_m", "max_depth_low_m", "max_depth_high_m"]].to_numpy(float),
                               alone.loc[m, ["max_depth_m", "max_depth_low_m", "max_depth_high_m"]].to_numpy(float),
                               rtol=1e-12, equal_nan=True)
            assert same == (m not in SIGMA_POINT_METHODS), (sig, m)


def test_a_point_off_the_horizon_meets_its_pitch_bound_first():
    """Issue 36, item 1 (pitch): the pitch's row offset is f (1 + c^2) phi, c = (v_R - c_y) / f. A pitch within the
    calibrated curves' bound on the horizon (0.8 deg <= 1 deg: the bound is an angle) is beyond it at c = 0.6."""
    from stereo_uq.core.errors import CurvesDoNotApplyError
    from stereo_uq.trust.regime_source import pitch_factors

    rig = RectifiedStereo(F, B, 607.19, 185.22)
    pitch = 0.8
    on, off = rig.project(np.array([[0.0, 0.0, 20.0]])), rig.project(np.array([[0.0, 12.0, 20.0]]))
    assert pitch_factors(rig, on)[0] == 1.0 and pitch_factors(rig, off)[0] == pytest.approx(1.35)
    res = triangulate_with_uncertainty(on, rig, pixel_sigma=S, calibration_sigma={"sigma_pitch_deg": pitch},
                                       allow_sweep=False)
    assert res.valid.all()
    with pytest.raises(CurvesDoNotApplyError, match="sigma_pitch_deg = 1.08 > 1.*off the horizon"):
        triangulate_with_uncertainty(off, rig, pixel_sigma=S, calibration_sigma={"sigma_pitch_deg": pitch},
                                     allow_sweep=False)


def test_the_calibrated_interval_holds_the_interpolation_in_the_yaw_ratio():
    """Issue 36, item 2: between tabulated yaw ratios the curves are interpolated linearly; the looked-up interval
    now holds the quadratic's answer through the three nearest tabulated ratios too, besides the linear one's own
    interval (and is the linear one's at a tabulated ratio)."""
    from stereo_uq.evaluation.thresholds import TRUST_CRITERIA, trust_thresholds
    from stereo_uq.trust.curves import curves_at, lookup_thresholds, shipped_curves

    curves = shipped_curves()[0]
    lin = curves[curves["method"] == "linearised"]

    def verdict(t):
        return t[(t["method"] == "linearised") & (t["criterion"] == "verdict")].iloc[0]

    def linear_only(q):
        c = curves_at(lin, 0.0, "gaussian", q, 5)
        m = c.assign(coverage=c["coverage_950"], coverage_se=c["coverage_950_se"])
        return verdict(trust_thresholds(m, {"coverage": 0.9, "hellinger": 0.1}, criteria=TRUST_CRITERIA))

    at_grid, plain = verdict(lookup_thresholds(lin, 0.9, 0.1, 0.95, yaw_ratio=0.5, input_dim=5)), linear_only(0.5)
    assert (at_grid[["threshold_low", "threshold_high"]] == plain[["threshold_low", "threshold_high"]]).all()
    q = 0.62
    wide, r = verdict(lookup_thresholds(lin, 0.9, 0.1, 0.95, yaw_ratio=q, input_dim=5)), linear_only(q)
    grid = [0.35, 0.5, 0.75]
    ks = [verdict(lookup_thresholds(lin, 0.9, 0.1, 0.95, yaw_ratio=g, input_dim=5))["threshold"] for g in grid]
    quad = np.polyval(np.polyfit(grid, ks, 2), q)
    assert wide["threshold_low"] <= min(r["threshold_low"], quad)
    assert wide["threshold_high"] >= max(r["threshold_high"], quad)
    assert wide["threshold_high"] - wide["threshold_low"] > r["threshold_high"] - r["threshold_low"]


def test_off_the_axis_the_focal_lengths_error_is_looked_up_in_the_cautious_of_both_sets():
    """Issue 36: off the axis the focal length's error moves Z and not X, a lateral error pixel noise does not see.
    With sigma_f / f = 0.02 a Monte Carlo of points at a = 0.5 (an independent sweep, other seeds and grid) crosses
    within the off-axis lookup's interval; the per-point API takes that lookup for such points and the on-axis one
    near the axis, where |a| sigma_f is within a tenth of the pixels' lateral sigma."""
    from stereo_uq.trust.curves import LATERAL_ON_AXIS, lateral_ratio

    cal = CalibrationSigmas(sigma_focal_px=0.02 * F)
    v = looked_up(F, B, S, ["linearised"], 0.9, 0.1, calibration=cal, off_axis=True)[1]
    off = v[(v["criterion"] == "verdict") & (v["method"] == "linearised")].iloc[0]
    m = sweep(F, B, S, np.geomspace(16, 8, 8), methods=["linearised"], samples=131072, seed=9, calibration=cal,
              axis_offset=0.5)
    r = trust_thresholds(m, DEFAULT_LIMITS)
    r = r[(r["criterion"] == "verdict") & (r["method"] == "linearised")].iloc[0]
    assert r["threshold_low"] <= off["threshold_high"] and off["threshold_low"] <= r["threshold_high"], (r, off)
    axis = looked_up(F, B, S, ["linearised"], 0.9, 0.1, calibration=cal)[1]
    axis = axis[(axis["criterion"] == "verdict") & (axis["method"] == "linearised")].iloc[0]
    assert off["threshold"] >= axis["threshold"]  # the cautious of the two
    S4 = np.eye(4) * S**2
    near = 0.5 * LATERAL_ON_AXIS * (S / np.sqrt(2)) / cal.sigma_focal_px  # |a| at half the limit
    assert lateral_ratio(near, cal.sigma_focal_px, S4) == pytest.approx(LATERAL_ON_AXIS / 2)
    rig = RectifiedStereo(F, B, 600.0, 180.0)
    P = np.array([[B + near * 20.0, 0.0, 20.0], [B + 0.5 * 20.0, 0.0, 20.0]])  # a in the right image: X = b + a Z
    res = triangulate_with_uncertainty(rig.project(P), rig, pixel_sigma=S, calibration_sigma=cal.as_dict(),
                                       method="linearised")
    assert "2 sources" in res.thresholds_source and "more cautious of the on- and off-axis" in res.thresholds_source


def test_cautious_thresholds_take_the_larger_threshold_and_the_span_of_both_intervals():
    import pandas as pd

    from stereo_uq.evaluation.thresholds import CROSSED, NOWHERE, WHOLE_RANGE
    from stereo_uq.trust.curves import cautious_thresholds

    def t(rows):
        return pd.DataFrame([dict(method=m, criterion="verdict", status=st, threshold=k, threshold_low=lo,
                                  threshold_high=hi, range_min=3.0) for m, st, k, lo, hi in rows])
    a = t([("x", CROSSED, 10.0, 9.0, 11.0), ("y", WHOLE_RANGE, 3.0, 3.0, 3.0), ("z", CROSSED, 5.0, 4.0, 6.0)])
    b = t([("x", CROSSED, 10.5, 8.0, 12.0), ("y", CROSSED, 4.0, 3.5, 4.5), ("z", NOWHERE, np.nan, np.nan, np.nan)])
    c = cautious_thresholds(a, b).set_index("method")
    assert c.loc["x", ["threshold", "threshold_low", "threshold_high"]].tolist() == [10.5, 8.0, 12.0]
    assert c.loc["y", "status"] == CROSSED and c.loc["y", "threshold"] == 4.0
    assert c.loc["z", "status"] == NOWHERE


def test_the_calibrated_interval_holds_the_interpolation_in_the_scale_ratio():
    """Between tabulated scale ratios the curves are interpolated linearly (after the yaw ratio along each); the
    interval holds the quadratic's answer through the three nearest tabulated scale ratios too, and at a tabulated
    scale ratio the lookup is that row's."""
    from stereo_uq.trust.curves import calibrated_scales, lookup_thresholds, shipped_curves

    curves = shipped_curves()[0]
    lin = curves[curves["method"] == "linearised"]

    def verdict(t):
        return t[(t["method"] == "linearised") & (t["criterion"] == "verdict")].iloc[0]

    grid = calibrated_scales(lin, 6)
    assert grid.size >= 3 and grid[0] == 0
    look = lambda s, widen=True: verdict(lookup_thresholds(lin, 0.9, 0.1, 0.95, yaw_ratio=0.5, input_dim=6,  # noqa: E731
                                                           scale_ratio=s, widen=widen))
    s = 0.5 * (grid[1] + grid[2])
    wide, plain = look(s), look(s, widen=False)
    ks = [look(g)["threshold"] for g in grid[:3]]
    quad = np.polyval(np.polyfit(grid[:3], ks, 2), s)
    assert min(ks[1], ks[2]) - 1e-9 <= plain["threshold"] <= max(ks[1], ks[2]) + 1e-9
    assert wide["threshold_low"] <= min(plain["threshold_low"], quad)
    assert wide["threshold_high"] >= max(plain["threshold_high"], quad)
    at = look(grid[1])
    assert at["threshold"] == look(grid[1], widen=False)["threshold"]


def test_a_sweep_beyond_the_curves_puts_its_points_where_the_points_are(monkeypatch):
    """Beyond the calibrated curves (a focal-length sigma of 3 % here) the library's per-point quick sweep once put
    every point on the axis with its yaw scaled, which leaves out the focal length's lateral error |a| sigma_f off
    the axis; it now draws its points at the group's offset in the right image, says so, and its table is the one a
    sweep at that offset gives."""
    from stereo_uq.core.errors import SweepWarning
    from stereo_uq.propagation.registry import COST_ORDER
    from stereo_uq.trust import regime_source
    from stereo_uq.trust.regime_source import _QUICK
    from stereo_uq.trust.sweeps import sweep_ratios

    monkeypatch.setattr(regime_source, "QUICK_SWEEP_RATIOS", (40.0, 5.0, 6))  # a coarser sweep: the plumbing's test
    _QUICK.clear()
    rig = RectifiedStereo(F, B, 607.19, 185.22)
    a = 0.6
    px = rig.project(np.array([[a * 20.0, 0.0, 20.0]]))
    cal = {"sigma_focal_px": 0.03 * F}
    with pytest.warns(SweepWarning):
        res = triangulate_with_uncertainty(px, rig, pixel_sigma=S, calibration_sigma=cal)
    (u_r,) = (px[:, 2] - rig.cx) / F
    assert f"its points at a = {round(u_r, 3):g} in the right image" in res.thresholds_source
    ratios = sweep_ratios((40.0, 5.0), 6, S * np.sqrt(2))
    want = trust_thresholds(sweep(F, B, S, ratios, 0.0, list(COST_ORDER), calibration=CalibrationSigmas(**cal),
                                  axis_offset=round(u_r, 3)), DEFAULT_LIMITS)
    got = next(iter(_QUICK.values()))[0]
    for m in ("linearised", "unscented"):
        g, w = (t[(t["method"] == m) & (t["criterion"] == "verdict")].iloc[0] for t in (got, want))
        assert g["threshold"] == pytest.approx(w["threshold"], rel=1e-12)
    _QUICK.clear()  # its coarse tables are no one else's
