"""The scale ratio's two parameters (issue 36, item 2): on the axis the focal length and the baseline scale the depth
alike, but the baseline moves the point along its ray and the focal length does not, which moved the thresholds by
5.8 % at the chapter's limits; so the scale sets are tabulated drawing each, and a ratio of both takes the more
cautious answer."""

import numpy as np

from stereo_uq.evaluation.thresholds import DEFAULT_LIMITS, trust_thresholds
from stereo_uq.pipeline.plan import curve_sets
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.trust.advice import looked_up
from stereo_uq.trust.curves import shipped_curves
from stereo_uq.trust.sweeps import sweep

F, B, S = 718.856, 0.5372, 0.5


def _verdict(t, method):
    return t[(t["criterion"] == "verdict") & (t["method"] == method)].iloc[0]


def test_a_baseline_dominated_scale_ratio_is_answered_inside_its_interval():
    """sigma_b / b = 0.02 (a small chessboard set's order) and the same ratio split evenly between f and b: an
    independent calibrated Monte Carlo on this rig (other seeds and grid) crosses within the looked-up interval, which
    is the baseline sets' (pure b) or spans both kinds (mixed)."""
    methods = ["linearised", "unscented"]
    s = 0.02
    for cal in (CalibrationSigmas(sigma_baseline_m=s * B),
                CalibrationSigmas(sigma_baseline_m=s * B / np.sqrt(2), sigma_focal_px=s * F / np.sqrt(2))):
        thr = looked_up(F, B, S, methods, 0.9, 0.1, calibration=cal)[1]
        m = sweep(F, B, S, np.geomspace(13.0, 8.0, 7), methods=methods, samples=131072, seed=13, calibration=cal)
        mc = trust_thresholds(m, DEFAULT_LIMITS)
        for name in methods:
            look, r = _verdict(thr, name), _verdict(mc, name)
            assert r["threshold_low"] <= look["threshold_high"] and look["threshold_low"] <= r["threshold_high"], (
                cal.describe(), name, r[["threshold", "threshold_low", "threshold_high"]].tolist(),
                look[["threshold", "threshold_low", "threshold_high"]].tolist())


def test_the_shipped_baseline_sets_draw_the_baseline_and_twin_the_focal_lengths_on_the_axis():
    curves = shipped_curves()[0]
    b = curves[(curves["baseline_share"] == 1.0)]
    f = curves[(curves["scale_ratio"] > 0) & (curves["baseline_share"] == 0.0)]
    assert len(b) and (b["axis_offset"] == 0).all()  # the baseline's error is along the ray: on the axis only
    key = ["scale_ratio", "yaw_ratio", "input_dim", "cx_ratio"]
    assert set(map(tuple, b[key].drop_duplicates().to_numpy())) == set(
        map(tuple, f.loc[f["axis_offset"] == 0, key].drop_duplicates().to_numpy()))
    assert set(np.unique(curves["baseline_share"])) == {0.0, 1.0}


def test_curve_sets_append_new_kinds_after_the_earlier_ones():
    """A set's part index is its place in the list: the kinds added later (cx twins, the baseline's sets) come after
    the earlier ones, so adding them leaves every earlier part as it was."""
    base = {"corr_u": [0.0, 0.5], "calibration": {"yaw_ratios": [0.5], "input_dims": [5, 6], "samples": 8192,
                                                  "scale_ratios": [0.02], "scale_yaw_ratios": [0.0],
                                                  "scale_axis_offsets": [0.5]}}
    plain = [s["key"] for s in curve_sets(base)]
    more = dict(base, calibration=dict(base["calibration"], cx_ratios=[30.0], scale_parameters=["focal", "baseline"]))
    full = curve_sets(more)
    assert [s["key"] for s in full[:len(plain)]] == plain
    extra = [s["key"] for s in full[len(plain):]]
    assert extra == ["gaussian|corr_u=0|yaw_ratio=0|cx_ratio=30", "gaussian|corr_u=0|yaw_ratio=0.5|cx_ratio=30",
                     "gaussian|corr_u=0|yaw_ratio=0|scale_ratio=0.02|cx_ratio=30",
                     "gaussian|corr_u=0|yaw_ratio=0|scale_ratio=0.02|axis_offset=0.5|cx_ratio=30",
                     "gaussian|corr_u=0|yaw_ratio=0|scale_ratio=0.02|baseline",
                     "gaussian|corr_u=0|yaw_ratio=0|scale_ratio=0.02|cx_ratio=30|baseline"]
    assert len({s["stream"] for s in full}) == len(full)  # every set its own seed


def test_measure_curves_keys_the_parameter_it_draws():
    """The twin and baseline sets say what they drew (columns cx_ratio and baseline_share), and drawing the baseline
    is not drawing the focal length (the same seed: the depth samples agree to first order, X's do not)."""
    import pytest

    from stereo_uq.trust.curve_measure import measure_curves

    ratios = np.geomspace(20.0, 8.0, 3)
    kw = dict(samples=8192, seed=5, block_size=8192, methods=["linearised"], scale_ratio=0.02, input_dims=[5])
    f = measure_curves(ratios, **kw)
    b = measure_curves(ratios, **kw, scale_parameter="baseline")
    t = measure_curves(ratios, **dict(kw, input_dims=[6]), cx_ratio=30.0)
    assert (f["baseline_share"] == 0).all() and (b["baseline_share"] == 1).all() and (t["baseline_share"] == 0).all()
    assert (f["cx_ratio"] == 0).all() and (t["cx_ratio"] == 30).all() and set(t["input_dim"]) == {6}
    assert np.allclose(f["scale_ratio"], 0.02) and np.allclose(b["scale_ratio"], 0.02)
    assert not np.array_equal(f["hellinger_exact"].to_numpy(), b["hellinger_exact"].to_numpy())
    with pytest.raises(ValueError, match="scale_parameter must be 'focal' or 'baseline', got 'cx'"):
        measure_curves(ratios, **kw, scale_parameter="cx")
