"""Issue 36, item 3: a --verify that resolves what it checks. At the printed interval's near end the method must
pass, at its far end fail, within the check's own Monte Carlo error, which it narrows until it is finer than the
interval; a lookup moved off the truth is caught."""

import numpy as np
import pandas as pd

from stereo_uq.cli.main import main
from stereo_uq.trust.verify import RESOLUTION, bracket_check, verify_lookup

RIG = dict(focal_px=1400.0, baseline_m=0.3, sigma_px=0.5)


def _row(h, h_se, cov=0.94, cov_se=0.002, valid=True):
    return pd.Series({"hellinger_exact": h, "hellinger_exact_se": h_se, "coverage": cov, "coverage_se": cov_se,
                      "kl_mc_method_nats": 0.0, "kl_mc_method_nats_se": 0.0, "method_valid": valid})


def test_the_bracket_agrees_disagrees_or_cannot_tell():
    limits = {"coverage": 0.9, "hellinger": 0.1}
    z = lambda k: 100.0 / k  # noqa: E731
    # near end passes, far end fails: agrees, with a tolerance well inside the interval
    ok, note, res = bracket_check(_row(0.095, 0.0005), _row(0.105, 0.0005), 12.0, 11.0, limits, "hellinger", z)
    assert ok is True and res <= RESOLUTION * 1.0 and "the check's tolerance" in note
    # a value equal to its limit within its uncertainty agrees (here at both ends of a narrow interval)
    assert bracket_check(_row(0.1005, 0.0005), _row(0.1, 0.0), 12.0, 11.9, limits, "hellinger", z)[0] is not False
    # the truth beyond the near end: the near end fails by more than its tolerance
    assert bracket_check(_row(0.104, 0.0005), _row(0.11, 0.0005), 12.0, 11.0, limits, "hellinger", z)[0] is False
    # the truth beyond the far end: the far end passes
    assert bracket_check(_row(0.09, 0.0005), _row(0.095, 0.0005), 12.0, 11.0, limits, "hellinger", z)[0] is False
    # nothing on the wrong side but a tolerance wider than the interval: cannot tell (not "agrees")
    ok, note, _ = bracket_check(_row(0.099, 0.004), _row(0.101, 0.004), 12.0, 11.0, limits, "hellinger", z)
    assert ok is None and "too wide to tell" in note
    # a non-binding criterion beyond its limit at the near end disagrees
    assert bracket_check(_row(0.095, 0.0005, cov=0.85), _row(0.105, 0.0005), 12.0, 11.0, limits, "hellinger",
                         z)[0] is False


def test_verify_resolves_the_lookup_and_catches_one_moved_off_the_truth():
    """The shipped lookup agrees, its tolerance finer than half the printed interval; the same table with
    linearisation's threshold moved 15 % nearer or farther (still a plausible interval) disagrees."""
    df, thr = verify_lookup(**RIG, methods=["linearised"], coverage_min=0.9, hellinger_max=0.1)
    r = df.iloc[0]
    assert r["check_consistent"] is not None and bool(r["check_consistent"]), r["check_note"]
    for factor in (1.15, 1 / 1.15):
        moved = thr.copy()
        row = (moved["method"] == "linearised") & (moved["criterion"] == "verdict")
        for c in ("threshold", "threshold_low", "threshold_high"):
            moved.loc[row, c] *= factor
        bad, _ = verify_lookup(**RIG, methods=["linearised"], coverage_min=0.9, hellinger_max=0.1, thresholds=moved)
        said = bad["check_consistent"].iloc[0]
        assert said is not None and not bool(said), (factor, bad["check_note"].iloc[0])


def test_advise_verify_prints_the_tolerance_it_used(capsys):
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5", "--methods",
                 "linearised", "--verify"]) == 0
    out = capsys.readouterr().out
    assert "check at each method's limit: all agree" in out and "the check's tolerance: +-" in out
    assert "samples a point" in out


def test_an_exact_value_at_an_interpolated_threshold_agrees_within_the_interpolations_error():
    """Issue 36: advise's sweep (0.1 px is below the shipped curves) judged the inverse-depth Gaussian's closed-form
    Hellinger distance 0.1000065 against 0.1 with 1e-9 and said DISAGREES; the sweep's linear interpolation of its
    crossing is only as good as the quadratic through the nearest points says."""
    from stereo_uq.trust.advice import _interpolation_tolerance, advise

    df, _ = advise(1400.0, 0.12, 0.1, methods=["inverse_depth"], samples=65536)
    r = df.iloc[0]
    assert bool(r["check_consistent"]), r["check_note"]
    # the tolerance itself: zero for a straight line, the quadratic's gap for a curved one
    k = np.geomspace(20, 5, 8)
    flat = pd.DataFrame({"method": "m", "method_valid": True, "d_over_sigma_d": k,
                         "hellinger_exact": 0.2 - 0.1 * np.log(k / 10)})
    assert _interpolation_tolerance(flat, "m", "hellinger", 10.0, 0.2) < 1e-12
    bent = flat.assign(hellinger_exact=0.2 - 0.1 * np.log(k / 10) + 0.05 * np.log(k / 10) ** 2)
    x = np.sort(k)
    i = np.searchsorted(x, 10.0)
    y = np.interp(10.0, x[i - 1:i + 1], bent.sort_values("d_over_sigma_d")["hellinger_exact"].to_numpy()[i - 1:i + 1])
    assert _interpolation_tolerance(bent, "m", "hellinger", 10.0, y) > 1e-4


def test_a_calibrated_lookup_is_resolved_by_verify_and_one_moved_off_it_is_caught():
    """Issue 36: --verify had judged the ensemble's Hellinger distance on 65536 samples whatever it drew, so it could
    not resolve a calibrated interval ("cannot tell"); it judges every sample now, raised until its tolerance is
    within half the interval, and a calibrated lookup moved 15 % off disagrees."""
    cal = {"sigma_yaw_deg": 0.01, "sigma_focal_px": 7.0}  # yaw ratio 0.35, scale ratio 0.005 on this rig
    kw = dict(**RIG, methods=["linearised"], coverage_min=0.9, hellinger_max=0.1, calibration=cal)
    df, thr = verify_lookup(**kw)
    r = df.iloc[0]
    assert r["check_consistent"] is not None and bool(r["check_consistent"]), r["check_note"]
    moved = thr.copy()
    row = (moved["method"] == "linearised") & (moved["criterion"] == "verdict")
    for c in ("threshold", "threshold_low", "threshold_high"):
        moved.loc[row, c] *= 1.15
    bad = verify_lookup(**kw, thresholds=moved)[0]
    said = bad["check_consistent"].iloc[0]
    assert said is not None and not bool(said), bad["check_note"].iloc[0]


def test_verify_off_the_axis_checks_the_off_axis_lookup_with_points_there():
    """Issue 36: --verify with --axis-offset had checked the on-axis lookup on the axis. Now its Monte Carlo's points
    sit at a = (u_R - cx) / f, where the focal length's error is a lateral one: the off-axis lookup (the more cautious
    of the on- and off-axis scale sets) agrees there, and the on-axis answer, which that error moves by 5-7 %, does
    not."""
    from stereo_uq.trust.advice import looked_up

    f, b, s = 718.856, 0.5372, 0.5
    cal = {"sigma_focal_px": 0.02 * f}
    kw = dict(focal_px=f, baseline_m=b, sigma_px=s, methods=["linearised"], coverage_min=0.9, hellinger_max=0.1,
              calibration=cal, axis_offset=0.5)
    df, thr = verify_lookup(**kw)
    r = df.iloc[0]
    assert r["check_consistent"] is not None and bool(r["check_consistent"]), r["check_note"]
    on_axis = looked_up(f, b, s, ["linearised"], 0.9, 0.1, calibration=cal)[1]
    v_on, v_off = (t[(t["criterion"] == "verdict") & (t["method"] == "linearised")].iloc[0] for t in (on_axis, thr))
    assert v_on["threshold"] < v_off["threshold"]
    said = verify_lookup(**kw, thresholds=on_axis)[0]["check_consistent"].iloc[0]
    assert said is not None and not bool(said)
