import numpy as np
import pandas as pd
import pytest

from stereo_uq.evaluation.thresholds import (
    CRITERIA,
    INTERVAL_Z,
    NOWHERE,
    UNDEFINED,
    crossing,
    regime_table,
    trust_thresholds,
)

LIMITS = {"coverage": 0.9, "hellinger": 0.1, "kl": 0.01}


def test_crossing_interpolates_in_log_x():
    x = np.array([100.0, 10.0, 1.0])
    y = 0.98 - 0.02 * np.log(100 / x)  # a straight line in log x: the monotone cubic is that line
    assert crossing(x, y, 0.9, "below") == pytest.approx(100 * np.exp(-4.0))
    y = np.array([0.95, 0.93, 0.5])
    t = crossing(x, y, 0.9, "below")
    assert 1.0 < t < 10.0  # inside its bracket
    assert crossing(x, np.array([0.96, 0.95, 0.94]), 0.9, "below") == 1.0  # never crossed
    assert crossing(x, np.array([0.5, 0.4, 0.3]), 0.9, "below") == 100.0  # crossed at once
    # divergences: interpolation in log y (a power law is a line there)
    t = crossing(x, np.array([1e-4, 1e-2, 1.0]), 0.1, "above")
    assert t == pytest.approx(10 ** 0.5)
    assert crossing(x[:2], np.array([0.95, 0.5]), 0.9, "below") == pytest.approx(100 * np.exp(-np.log(10) * 0.05 / 0.45))


def test_the_linearised_coverage_crossing_matches_exact_quadrature():
    """Coverage is concave in log(d / sigma_d) at its crossing: on the full config's sweep spacing a straight
    line between the bracketing points is biased high (5.13); the monotone cubic lands on the exact 5.115."""
    from quadrature_coverage import exact_cov
    from scipy import optimize

    exact = optimize.brentq(lambda t: exact_cov(t) - 0.9, 3.5, 8.0, xtol=1e-6)
    assert exact == pytest.approx(5.1153, abs=2e-3)
    grid = np.geomspace(273.0, 3.4, 24)  # the full config's depth sweep in d / sigma_d
    cov = np.array([exact_cov(t) for t in grid])
    got = crossing(grid, cov, 0.9, "below")
    k = int(np.argmax(cov < 0.9))
    lin = np.exp(np.log(grid[k - 1]) + (0.9 - cov[k - 1]) / (cov[k] - cov[k - 1]) * np.log(grid[k] / grid[k - 1]))
    assert abs(got - exact) < 0.004 and abs(lin - exact) > 0.01, (got, lin, exact)


def _sweep(x, **over):
    df = pd.DataFrame({"method": "m", "variant": "default", "d_over_sigma_d": x, "geometry": "rectified",
                       "coverage": 0.95 - 0.3 * np.exp(-x / 5), "coverage_se": np.full(x.size, 0.005),
                       "hellinger_exact": 0.5 / x, "hellinger_exact_se": 0.01 / x,
                       "kl_mc_method_nats": 1 / x**2, "kl_mc_method_nats_se": 1e-4 / x, "method_valid": True})
    return df.assign(**over)


def test_thresholds_intervals_and_verdict():
    x = np.geomspace(100, 2, 12)
    out = trust_thresholds(_sweep(x), LIMITS).set_index("criterion")
    true_cov = -5 * np.log(0.05 / 0.3)  # where 0.95 - 0.3 exp(-x/5) = 0.9
    assert out.loc["coverage", "threshold"] == pytest.approx(true_cov, rel=0.05)
    assert out.loc["coverage", "threshold_low"] < out.loc["coverage", "threshold"] < out.loc["coverage", "threshold_high"]
    assert out.loc["hellinger", "threshold"] == pytest.approx(5.0, rel=1e-6)  # 0.5 / x = 0.1, log-log linear
    # the interval is the crossing of the metric -+ z s.e.: (0.5 -+ z 0.01) / x = 0.1
    assert out.loc["hellinger", "threshold_low"] == pytest.approx((0.5 - INTERVAL_Z * 0.01) / 0.1, rel=1e-6)
    assert out.loc["hellinger", "threshold_high"] == pytest.approx((0.5 + INTERVAL_Z * 0.01) / 0.1, rel=1e-6)
    assert out.loc["kl", "threshold"] == pytest.approx(10.0, rel=1e-6) and out.loc["kl", "role"] == "reported"
    # the verdict is the first trust criterion to fail (hellinger at 5 vs coverage at ~9): coverage binds
    v = out.loc["verdict"]
    assert v["role"] == "binding: coverage" and v["threshold"] == out.loc["coverage", "threshold"]
    assert v["threshold_low"] == max(out.loc["coverage", "threshold_low"], out.loc["hellinger", "threshold_low"])
    assert (out["status"] == "crossed").all()
    assert set(out.index) == set(CRITERIA) | {"verdict"}


def test_undefined_points_fail_and_missing_metrics_raise():
    x = np.array([50.0, 20.0, 8.0, 4.0])
    df = _sweep(x, coverage=[0.95, 0.95, 0.95, np.nan], method_valid=[True, True, True, False])
    out = trust_thresholds(df, LIMITS).set_index("criterion")
    assert 4.0 < out.loc["coverage", "threshold"] < 8.0  # the invalid point at 4 fails
    assert out.loc["coverage", "status"] == "crossed (method undefined beyond)"
    bad = _sweep(x, hellinger_exact=[0.01, np.nan, 0.02, 0.03])
    with pytest.raises(ValueError, match="hellinger_exact is not finite at d/sigma_d = 20"):
        trust_thresholds(bad, LIMITS)
    with pytest.raises(ValueError, match="limits lack"):
        trust_thresholds(df, {"coverage": 0.9})


def test_a_method_undefined_at_every_point_is_undefined_not_untrusted():
    """No Gaussian anywhere on the sweep (Gauss-Hermite's grid on a many-parameter input) is its own status:
    "not trusted anywhere" would claim a comparison that was never made."""
    x = np.array([50.0, 20.0, 8.0, 4.0])
    nan = [np.nan] * 4
    df = _sweep(x, coverage=nan, coverage_se=nan, hellinger_exact=nan, hellinger_exact_se=nan, kl_mc_method_nats=nan,
                kl_mc_method_nats_se=nan, method_valid=[False] * 4)
    out = trust_thresholds(df, LIMITS).set_index("criterion")
    assert (out["status"] == UNDEFINED).all()
    # one defined point that fails the limit: measured, and not trusted anywhere
    fails = _sweep(x, coverage=[0.5, np.nan, np.nan, np.nan], method_valid=[True, False, False, False])
    assert trust_thresholds(fails, LIMITS).set_index("criterion").loc["coverage", "status"] == NOWHERE


def test_regime_table_depths():
    x = np.geomspace(100, 2, 12)
    out = regime_table(_sweep(x), LIMITS, focal_px=700.0, baseline_m=0.5, sigma_px=0.5, corr_u=0.5)
    # sigma_d = 0.5 sqrt(2 (1 - 0.5)) = 0.5: Z = f b / (t sigma_d)
    np.testing.assert_allclose(out["depth_m"], 700 * 0.5 / (out["threshold"] * 0.5))
    assert (out["depth_low_m"] >= out["depth_high_m"]).all()
