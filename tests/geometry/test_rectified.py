import numpy as np
import pytest
from scipy.optimize import minimize_scalar
from testdata import random_points

from stereo_uq.core.numdiff import central_jacobian
from stereo_uq.geometry.rectified import RectifiedStereo


def test_round_trip(stereo, rng):
    P = random_points(rng, 500)
    np.testing.assert_allclose(stereo.triangulate(stereo.project(P)), P, atol=1e-9)


def test_projection_geometry(stereo):
    pix = stereo.project(np.array([[1.0, -0.5, 10.0]]))[0]
    f, b = stereo.focal_px, stereo.baseline_m
    assert pix[0] - pix[2] == pytest.approx(f * b / 10.0)  # d = f b / Z
    assert pix[1] == pix[3]
    assert pix[0] == pytest.approx(f * 0.1 + stereo.cx) and pix[1] == pytest.approx(-f * 0.05 + stereo.cy)


def test_shapes(stereo, rng):
    pix = stereo.project(random_points(rng, 12)).reshape(3, 4, 4)
    assert stereo.triangulate(pix).shape == (3, 4, 3)
    assert stereo.jacobian(pix[0]).shape == (4, 3, 4)
    assert stereo.hessian(pix[0]).shape == (4, 3, 4, 4)
    with pytest.raises(ValueError, match=r"\(\.\.\., 4\)"):
        stereo.triangulate(np.zeros((5, 3)))


def test_non_positive_disparity_gives_nan_rows(stereo):
    pix = np.array([[600.0, 180.0, 590.0, 180.0], [600.0, 180.0, 600.0, 180.0], [600.0, 180.0, 610.0, 181.0]])
    out = stereo.triangulate(pix)
    assert np.isfinite(out[0]).all()
    assert np.isnan(out[1:]).all()


def test_vertical_uses_least_squares_mean(stereo):
    """With vL != vR the Y of triangulate minimises the vertical reprojection error at that depth."""
    pix = np.array([620.0, 150.0, 600.0, 153.0])
    X, Y, Z = stereo.triangulate(pix)
    f, cy = stereo.focal_px, stereo.cy
    res = minimize_scalar(lambda y: (pix[1] - (f * y / Z + cy)) ** 2 + (pix[3] - (f * y / Z + cy)) ** 2,
                          bounds=(-10, 10), method="bounded", options={"xatol": 1e-12})
    assert Y == pytest.approx(res.x, abs=1e-8)


def test_jacobian_and_hessian_match_central_differences(stereo, rng):
    pix = stereo.project(random_points(rng, 40))
    J = stereo.jacobian(pix)
    np.testing.assert_allclose(J, central_jacobian(stereo.triangulate, pix), rtol=1e-6, atol=1e-9)
    H = stereo.hessian(pix)
    H_num = central_jacobian(lambda p: stereo.jacobian(p).reshape(p.shape[:-1] + (12,)), pix).reshape(40, 3, 4, 4)
    np.testing.assert_allclose(H, H_num, rtol=1e-5, atol=1e-6 * np.abs(H).max())
    np.testing.assert_allclose(H, np.swapaxes(H, -1, -2))


def test_jacobian_is_exact_where_terms_cancel(stereo, rng):
    """dX/duL = b / d - b (uL - cx) / d^2 cancels when uR ~ cx; against exact rational arithmetic."""
    from fractions import Fraction as F

    x = np.column_stack([stereo.cx + rng.uniform(1, 30, 200), rng.uniform(0, 300, 200),
                         stereo.cx + rng.normal(0, 1e-6, 200), rng.uniform(0, 300, 200)])
    J = stereo.jacobian(x)
    b, cx = F(stereo.baseline_m), F(stereo.cx)
    for i in range(200):
        uL, _, uR, _ = (F(float(v)) for v in x[i])
        exact = b * (cx - uR) / (uL - uR) ** 2
        assert abs(F(float(J[i, 0, 0])) - exact) <= 1e-15 * abs(exact)


def test_invalid_rig():
    with pytest.raises(ValueError, match="baseline_m"):
        RectifiedStereo(700.0, 0.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="focal_px"):
        RectifiedStereo(-700.0, 0.5, 0.0, 0.0)
