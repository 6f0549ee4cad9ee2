import numpy as np
import pandas as pd
import pytest

from stereo_uq.regime import crossing, trust_thresholds


def test_crossing_interpolates_in_log_x():
    x = np.array([100.0, 10.0, 1.0])
    y = np.array([0.95, 0.93, 0.5])
    # between x = 10 (0.93) and 1 (0.5): 0.9 is reached at t = 0.03 / 0.43 of the way in log x
    t = crossing(x, y, 0.9, "below")
    assert t == pytest.approx(10 ** (1 - 0.03 / 0.43))
    assert crossing(x, np.array([0.96, 0.95, 0.94]), 0.9, "below") == 1.0  # never crossed
    assert crossing(x, np.array([0.5, 0.4, 0.3]), 0.9, "below") == 100.0  # crossed at once
    # KL: interpolation in log y
    t = crossing(x, np.array([1e-4, 1e-2, 1.0]), 0.1, "above")
    assert t == pytest.approx(10 ** 0.5)


def test_thresholds_and_intervals():
    x = np.geomspace(100, 2, 12)
    cov = 0.95 - 0.3 * np.exp(-x / 5)  # decreasing coverage towards small d/sigma_d
    df = pd.DataFrame({"method": "m", "variant": "default", "d_over_sigma_d": x, "coverage": cov,
                       "coverage_se": np.full(12, 0.005), "kl_mc_method_nats": 1 / x**2,
                       "kl_mc_method_nats_se": 1e-4 / x})
    out = trust_thresholds(df, coverage_min=0.9, kl_max=0.01).set_index("criterion")
    true_cov = -5 * np.log(0.05 / 0.3)  # where 0.95 - 0.3 exp(-x/5) = 0.9
    assert out.loc["coverage", "threshold"] == pytest.approx(true_cov, rel=0.05)
    assert out.loc["coverage", "threshold_low"] < out.loc["coverage", "threshold"] < out.loc["coverage", "threshold_high"]
    assert out.loc["kl", "threshold"] == pytest.approx(10.0, rel=1e-6)  # 1/x^2 = 0.01 exactly, log-log linear
    assert (out["status"] == "crossed").all()


def test_invalid_and_unstable_points_are_violations():
    x = np.array([50.0, 20.0, 8.0, 4.0])
    df = pd.DataFrame({"method": "m", "variant": "default", "d_over_sigma_d": x,
                       "coverage": [0.95, 0.95, 0.95, np.nan], "coverage_se": [0.001, 0.001, 0.001, np.nan],
                       "kl_mc_method_nats": [1e-4, 1e-4, 1e-3, np.nan], "kl_mc_method_nats_se": [1e-5] * 3 + [np.nan],
                       "method_valid": [True, True, True, False], "moments_unstable": [False, False, True, False]})
    out = trust_thresholds(df, 0.9, 0.05).set_index("criterion")
    assert 4.0 < out.loc["coverage", "threshold"] < 8.0  # the invalid point at 4 fails
    assert 8.0 <= out.loc["kl", "threshold"] <= 20.0  # the unstable point at 8 fails for KL
