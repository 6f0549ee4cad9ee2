"""Correlated calibration parameters looked up in the independent calibrated curves (stereo_uq.trust.curve_corr):
the reduction's algebra against a Monte Carlo of the depth, and a real calibration's covariance against its own
correlated Monte Carlo."""

import numpy as np
import pytest

from stereo_uq.evaluation.thresholds import DEFAULT_LIMITS, trust_thresholds
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.calibrated import CalibrationSigmas, triangulate_perturbed
from stereo_uq.trust.curve_corr import DECORRELATION_MAX, decorrelated
from stereo_uq.trust.curves import calibrated_key, shipped_frame

#: The bootstrap covariance (200 re-calibrations) `stereo-uq calibrate` writes for the 13 chessboard pairs shipped in
#: data/opencv_chessboard (9 x 6 board, 25 mm squares): sigmas (focal px, baseline m, cx px, cy px, yaw rad, pitch
#: rad) and correlations rounded to two digits; its rectified rig is f = 518.84 px, b = 83.45 mm.
REAL_SIGMAS = np.array([0.8308, 2.186e-4, 1.458, 0.4535, 6.083e-4, 7.149e-3])
REAL_CORRELATION = np.array([[1.0, 0.56, -0.07, 0.07, 0.56, 0.44],
                             [0.56, 1.0, -0.13, -0.55, 0.99, 0.82],
                             [-0.07, -0.13, 1.0, 0.36, -0.11, -0.39],
                             [0.07, -0.55, 0.36, 1.0, -0.56, -0.43],
                             [0.56, 0.99, -0.11, -0.56, 1.0, 0.8],
                             [0.44, 0.82, -0.39, -0.43, 0.8, 1.0]])
REAL_F, REAL_B = 518.84, 0.08345


def _real(pitch_deg: float | None = None):
    """The real covariance; ``pitch_deg``: its pitch sigma put there (the correlations kept)."""
    s = REAL_SIGMAS.copy()
    if pitch_deg is not None:
        s[5] = np.radians(pitch_deg)
    return CalibrationSigmas.from_covariance(REAL_CORRELATION * np.outer(s, s))


def _depths(rig, cal, d0, sigma_px, n, seed):
    rng = np.random.default_rng(seed)
    mu = np.array([rig.cx + d0, rig.cy, rig.cx, rig.cy])
    x = mu + sigma_px * rng.standard_normal((n, 4))
    theta = rng.multivariate_normal(np.zeros(6), cal.covariance, size=n, method="eigh")
    return triangulate_perturbed(rig, x, theta)[:, 2]


def test_a_correlated_scale_and_yaw_is_an_affine_map_of_an_independent_depth():
    """Z = f b (1 + s) / (d0 + u), s correlated with the yaw's offset in u: the correlated depth is
    f b beta + (1 - beta d0) times the depth of the independent calibration decorrelated() gives at d0 (module
    docstring of curve_corr): its spread is (1 - beta d0) = 0.78 times that one's, and its shape (quantiles about the
    median in units of the spread) the same, while the marginal sigmas alone miss the spread by a fifth."""
    rig = RectifiedStereo(700.0, 0.5, 320.0, 240.0)
    sd, k, s_b, q, rho = 0.5 * np.sqrt(2), 12.0, 0.05, 0.5, 0.9
    R = np.eye(6)
    R[1, 4] = R[4, 1] = rho
    cal = CalibrationSigmas(sigma_baseline_m=s_b * rig.baseline_m, sigma_yaw_deg=np.degrees(q * sd / rig.focal_px),
                            correlation=tuple(map(tuple, R)))
    dec, bd = decorrelated(cal, rig.focal_px, rig.baseline_m, sd, k)
    assert not dec.correlated and dec.sigma_yaw_deg == cal.sigma_yaw_deg and 0.15 < bd < DECORRELATION_MAX
    n = 400_000
    z_c, z_d = _depths(rig, cal, k * sd, 0.5, n, 1), _depths(rig, dec, k * sd, 0.5, n, 2)
    marg = CalibrationSigmas(sigma_baseline_m=cal.sigma_baseline_m, sigma_yaw_deg=cal.sigma_yaw_deg)
    z_m = _depths(rig, marg, k * sd, 0.5, n, 3)
    assert np.std(z_c) / ((1 - bd) * np.std(z_d)) == pytest.approx(1.0, abs=0.01)
    assert np.std(z_m) / np.std(z_c) > 1.15
    p = [0.01, 0.02, 0.1, 0.25, 0.75, 0.9, 0.98, 0.99]
    shape_c, shape_d = ((np.quantile(z, p) - np.median(z)) / np.std(z) for z in (z_c, z_d))
    np.testing.assert_allclose(shape_c, shape_d, atol=0.015)


def test_a_correlation_too_strong_for_the_reduction_is_refused():
    sd = 0.3 * np.sqrt(2)
    R = np.eye(6)
    R[1, 4] = R[4, 1] = 1.0
    cal = CalibrationSigmas(sigma_baseline_m=0.02 * REAL_B, sigma_yaw_deg=np.degrees(0.3 * sd / REAL_F),
                            correlation=tuple(map(tuple, R)))
    why = calibrated_key(shipped_frame(), cal, REAL_F, REAL_B, sd).why
    assert "correlated calibration parameters" in why and "beta d0" in why


def test_a_real_calibrations_correlated_covariance_is_looked_up_and_agrees_with_its_monte_carlo():
    """Issue 36: every real calibration file's covariance is correlated (baseline and yaw by 0.99), and it swept. It is
    looked up now, in the independent brackets of curve_corr (with its own pitch, 0.41 deg, within the pitch's bound
    of 1 deg), and a correlated Monte Carlo on that rig (numpy's draws of the full covariance) crosses inside the
    looked-up interval; the library's per-point answer needs no sweep. With a pitch beyond the bound it is refused
    for the pitch, not for the correlation."""
    from stereo_uq import triangulate_with_uncertainty
    from stereo_uq.trust.advice import looked_up
    from stereo_uq.trust.sweeps import sweep

    s = 0.3
    assert "sigma_pitch_deg = 1.2 > 1" in calibrated_key(shipped_frame(), _real(1.2), REAL_F, REAL_B, s * np.sqrt(2)).why
    cal = _real()
    key = calibrated_key(shipped_frame(), cal, REAL_F, REAL_B, s * np.sqrt(2))
    assert cal.correlated and key.why == "" and len(key.brackets) >= 2 and key.input_dim == 10
    methods = ["linearised", "unscented"]
    thr = looked_up(REAL_F, REAL_B, s, methods, 0.9, 0.1, calibration=cal)[1]
    verdict = thr[thr["criterion"] == "verdict"].set_index("method")
    k0 = float(verdict.loc["linearised", "threshold"])
    m = sweep(REAL_F, REAL_B, s, np.geomspace(1.2 * k0, 0.85 * k0, 7), methods=methods, samples=131072, seed=19,
              calibration=cal)
    mc = trust_thresholds(m, DEFAULT_LIMITS)
    for name in methods:
        look = verdict.loc[name]
        r = mc[(mc["criterion"] == "verdict") & (mc["method"] == name)].iloc[0]
        assert r["threshold_low"] <= look["threshold_high"] and look["threshold_low"] <= r["threshold_high"], (name, r)
    rig = RectifiedStereo(REAL_F, REAL_B, 337.7, 243.9)
    res = triangulate_with_uncertainty(rig.project(np.array([[0.1, 0.05, 2.0]])), rig, pixel_sigma=s,
                                       calibration_cov=cal.covariance, allow_sweep=False)
    assert res.valid.all()
