import cv2
import numpy as np
import pytest
from testdata import random_points

from stereo_uq.geometry.camera import PinholeCamera
from stereo_uq.geometry.models import build_model
from stereo_uq.geometry.twoview import TwoViewRig, rectify


@pytest.fixture
def verged():
    cam = PinholeCamera(718.856, 718.856, 607.19, 185.21)
    return TwoViewRig.verged(cam, 0.5372, 2.0)


def test_verged_geometry(verged):
    np.testing.assert_allclose(verged.centre_left, 0, atol=1e-15)
    np.testing.assert_allclose(verged.centre_right, [0.5372, 0, 0], atol=1e-15)
    # optical axes cross at Z = b / (2 tan(half vergence)) on the mid line
    Zc = 0.5372 / (2 * np.tan(np.deg2rad(1.0)))
    pix = verged.project(np.array([[0.5372 / 2, 0.0, Zc]]))[0]
    np.testing.assert_allclose(pix, [607.19, 185.21, 607.19, 185.21], atol=1e-6)


def test_triangulation_round_trip(verged, rng):
    P = random_points(rng, 200, 3, 40) * [0.3, 0.3, 1]
    pix = verged.project(P)
    np.testing.assert_allclose(verged.triangulate_dlt(pix), P, atol=1e-9)
    np.testing.assert_allclose(verged.triangulate_midpoint(pix), P, atol=1e-9)
    np.testing.assert_allclose(rectify(verged).triangulate(pix), P, atol=1e-9)


def test_dlt_matches_opencv_on_noisy_pixels(verged, rng):
    P = random_points(rng, 100, 3, 40) * [0.3, 0.3, 1]
    pix = verged.project(P) + rng.normal(0, 1.0, (100, 4))
    Pl, Pr = verged.projection_matrices()
    h = cv2.triangulatePoints(Pl, Pr, pix[:, :2].T.copy(), pix[:, 2:].T.copy())
    np.testing.assert_allclose(verged.triangulate_dlt(pix), (h[:3] / h[3]).T, rtol=1e-7, atol=1e-9)


def test_epipolar_constraint_and_rank(verged, rng):
    P = random_points(rng, 50, 3, 40) * [0.3, 0.3, 1]
    pix = verged.project(P)
    F = verged.fundamental_matrix()
    hl = np.column_stack([pix[:, :2], np.ones(50)])
    hr = np.column_stack([pix[:, 2:], np.ones(50)])
    assert np.abs(np.einsum("ni,ij,nj->n", hr, F, hl)).max() < 1e-10
    assert np.linalg.matrix_rank(F, tol=1e-10) == 2
    E = verged.essential_matrix()
    s = np.linalg.svd(E, compute_uv=False)
    assert s[0] == pytest.approx(s[1]) and abs(s[2]) < 1e-12


def test_rectification_aligns_rows(verged, rng):
    P = random_points(rng, 50, 3, 40) * [0.3, 0.3, 1]
    rect = rectify(verged)
    rp = rect.rectify_pixels(verged.project(P))
    np.testing.assert_allclose(rp[:, 1], rp[:, 3], atol=1e-9)
    np.testing.assert_allclose(rect.stereo.project(rect.points_to_rectified(P)), rp, atol=1e-8)


def test_numerical_jacobians_equal_rectified_analytic(stereo, rng):
    """DLT and midpoint on the general form of a rectified rig: along perturbations that keep the
    measurement epipolar-consistent (uL, uR, and vL, vR together) both are exact triangulation,
    so their Jacobians there equal the analytic rectified one."""
    rig = TwoViewRig.from_rectified(stereo)
    pix = stereo.project(random_points(rng, 30, 3, 40))
    dirs = np.array([[1.0, 0, 0, 0], [0, 0, 1.0, 0], [0, 1.0, 0, 1.0]]).T  # (4, 3)
    J = stereo.jacobian(pix)
    for jac in (rig.jacobian_dlt(pix), rig.jacobian_midpoint(pix)):
        np.testing.assert_allclose(jac @ dirs, J @ dirs, rtol=1e-6, atol=1e-6 * np.abs(J).max())


def test_distorted_model_round_trip_and_derivatives(rng):
    m = build_model("distorted", 718.856, 0.5372, 607.19, 185.21, dist=(-0.2, 0.05, 1e-3, -5e-4, 0.0))
    P = random_points(rng, 20, 4, 40) * [0.2, 0.2, 1]
    pix = m.project(P)
    np.testing.assert_allclose(m.triangulate(pix), P, atol=1e-9)
    r = build_model("rectified", 718.856, 0.5372, 607.19, 185.21)
    # with zero distortion the numerical Hessian reproduces the analytic one
    m0 = build_model("distorted", 718.856, 0.5372, 607.19, 185.21)
    p0 = r.project(P)
    np.testing.assert_allclose(m0.hessian(p0), r.hessian(p0), rtol=1e-4, atol=1e-4 * np.abs(r.hessian(p0)).max())


def test_bad_rig_inputs():
    cam = PinholeCamera(700.0, 700.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="vergence"):
        TwoViewRig.verged(cam, 0.5, 200.0)
    with pytest.raises(ValueError, match="geometry"):
        build_model("fisheye", 700.0, 0.5, 0.0, 0.0)
