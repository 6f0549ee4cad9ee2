"""Calibration uncertainty (linearised): the perturbed triangulation, its analytic Jacobian against finite
differences, and the depth variance against its closed forms."""

import numpy as np
import pytest
from testdata import KITTI

from stereo_uq.calibration.share import depth_variance_shares
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.calibrated import PARAMETERS, calibration_jacobian, parameter_covariance, triangulate_perturbed

RIG = RectifiedStereo(**KITTI)


def test_zero_parameters_are_the_rig_and_the_jacobian_is_the_derivative():
    rng = np.random.default_rng(1)
    P = np.column_stack([rng.uniform(-10, 10, 20), rng.uniform(-2, 2, 20), rng.uniform(5, 80, 20)])
    x = RIG.project(P)
    np.testing.assert_allclose(triangulate_perturbed(RIG, x, np.zeros(6)), RIG.triangulate(x), rtol=1e-12)
    J = calibration_jacobian(RIG, x)
    steps = np.array([1e-3, 1e-6, 1e-3, 1e-3, 1e-7, 1e-7])
    for k in range(6):
        e = np.zeros(6)
        e[k] = steps[k]
        fd = (triangulate_perturbed(RIG, x, e) - triangulate_perturbed(RIG, x, -e)) / (2 * steps[k])
        np.testing.assert_allclose(J[:, :, k], fd, rtol=1e-5, atol=1e-9, err_msg=PARAMETERS[k][0])


def test_yaw_at_the_image_centre_is_disparity_noise():
    """var(Z) = (Z^2 / (f b))^2 (sigma_d^2 + sigma_delta^2), sigma_delta = f tan(sigma_psi) ~ f sigma_psi."""
    x = RIG.project(np.array([[0.0, 0.0, 40.0]]))
    x[0, 2] = RIG.cx  # the right pixel at the image centre: the yaw's offset is f tan(psi) there
    x[0, 0] = RIG.cx + RIG.focal_px * RIG.baseline_m / 40.0
    sig = 0.3
    S = pixel_covariance(np.array([sig]))
    r = depth_variance_shares(RIG, x, S, {"sigma_yaw_deg": 0.005})
    Z, fb = 40.0, RIG.focal_px * RIG.baseline_m
    s_delta = RIG.focal_px * np.deg2rad(0.005)
    assert r["var_z_m2"][0] == pytest.approx((Z**2 / fb) ** 2 * (2 * sig**2 + s_delta**2), rel=1e-10)
    assert r["yaw"][0] == pytest.approx(s_delta**2 / (2 * sig**2 + s_delta**2), rel=1e-10)


def test_focal_length_and_baseline_scale_the_depth():
    x = RIG.project(np.array([[1.5, -0.4, 25.0]]))
    S = pixel_covariance(np.array([0.5]))
    sf, sb = 1.2, 0.002
    r = depth_variance_shares(RIG, x, S, {"sigma_focal_px": sf, "sigma_baseline_m": sb})
    Z, f, b = 25.0, RIG.focal_px, RIG.baseline_m
    want = (Z**2 / (f * b)) ** 2 * 2 * 0.25 + Z**2 * ((sf / f) ** 2 + (sb / b) ** 2)
    assert r["var_z_m2"][0] == pytest.approx(want, rel=1e-9)
    assert r["pixels"][0] + r["focal"][0] + r["baseline"][0] == pytest.approx(1.0)
    assert r["cx"][0] == r["cy"][0] == r["pitch"][0] == 0.0  # they move X and Y, never Z


def test_bad_sigmas_name_the_key():
    with pytest.raises(ValueError, match="sigma_yaw_deg must be a finite number >= 0"):
        parameter_covariance({"sigma_yaw_deg": -1})
    with pytest.raises(ValueError, match=r"unknown key\(s\) \['sigma_roll_deg'\]"):
        parameter_covariance({"sigma_roll_deg": 0.1})
