import cv2
import numpy as np
import pytest

from stereo_uq.core.numdiff import central_jacobian
from stereo_uq.geometry.camera import PinholeCamera, distort, distortion_jacobian, undistort

DIST = (-0.28, 0.09, 1.2e-3, -6e-4, -0.015)


def test_projection_matches_opencv(rng):
    cam = PinholeCamera(721.5, 719.0, 609.6, 172.9, dist=DIST)
    P = np.column_stack([rng.uniform(-8, 8, 200), rng.uniform(-2, 2, 200), rng.uniform(4, 60, 200)])
    ours = cam.project(P)
    cv, _ = cv2.projectPoints(P.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), cam.K, np.array(DIST))
    np.testing.assert_allclose(ours, cv.reshape(-1, 2), atol=1e-9)


def test_undistort_matches_opencv_and_inverts(rng):
    xy = rng.uniform(-0.4, 0.4, (300, 2))
    xd = distort(xy, DIST)
    np.testing.assert_allclose(undistort(xd, DIST), xy, atol=1e-12)
    K = np.eye(3)
    cv = cv2.undistortPoints(xd.reshape(-1, 1, 2), K, np.array(DIST),
                             criteria=(cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-15)).reshape(-1, 2)
    np.testing.assert_allclose(undistort(xd, DIST), cv, atol=1e-8)


def test_undistort_reports_non_convergence():
    with pytest.raises(ValueError, match="did not converge"):
        undistort(np.array([[3.0, 3.0]]), (-0.9, 0.0, 0.0, 0.0, 0.0), max_iter=5)


def test_jacobians_match_central_differences(rng):
    cam = PinholeCamera(700.0, 690.0, 600.0, 180.0, skew=0.5, dist=DIST)
    P = np.column_stack([rng.uniform(-5, 5, 50), rng.uniform(-1, 1, 50), rng.uniform(5, 40, 50)])
    _, J = cam.project(P, jacobian=True)
    J_num = central_jacobian(lambda q: cam.project(q.reshape(-1, 3)).reshape(q.shape[:-1] + (2,)), P)
    np.testing.assert_allclose(J, J_num, rtol=1e-6, atol=1e-6 * np.abs(J).max())
    xy = rng.uniform(-0.4, 0.4, (50, 2))
    np.testing.assert_allclose(distortion_jacobian(xy, DIST), central_jacobian(lambda z: distort(z, DIST), xy), atol=1e-8)


def test_normalised_pixel_round_trip_with_skew(rng):
    cam = PinholeCamera(700.0, 690.0, 600.0, 180.0, skew=2.0)
    px = rng.uniform(0, 1000, (20, 2))
    np.testing.assert_allclose(cam.normalised_to_pixels(cam.pixels_to_normalised(px)), px, atol=1e-10)
    # K maps homogeneous normalised coordinates to pixels
    xy = cam.pixels_to_normalised(px)
    h = np.column_stack([xy, np.ones(20)]) @ cam.K.T
    np.testing.assert_allclose(h[:, :2], px, atol=1e-10)


def test_bad_camera_values():
    with pytest.raises(ValueError, match="fx"):
        PinholeCamera(-1.0, 1.0, 0.0, 0.0)
    with pytest.raises(ValueError, match="at most 5"):
        PinholeCamera(1.0, 1.0, 0.0, 0.0, dist=(0,) * 6)
    with pytest.raises(ValueError, match="Z > 0"):
        PinholeCamera(1.0, 1.0, 0.0, 0.0).project(np.array([[0.0, 0.0, -1.0]]))
