"""triangulate_with_uncertainty as a user reads it: the point, the method's mean, pixels by name, bad points
marked per point, errors naming what the user passed, one summary line."""

import logging

import numpy as np
import pandas as pd
import pytest
from testdata import KITTI

from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.propagators import unscented
from stereo_uq.uncertainty import triangulate_with_uncertainty

RIG = RectifiedStereo(**KITTI)


def _thr(t_lin=12.0, t_ut=8.0):
    rows = [{"method": m, "variant": "default", "criterion": "verdict", "threshold": t, "threshold_low": t,
             "threshold_high": t, "status": "crossed", "range_min": 3.0}
            for m, t in (("linearised", t_lin), ("unscented", t_ut), ("cubature", 8.5), ("second_order", 9.0),
                         ("gauss_hermite", 8.2))]
    return pd.DataFrame(rows)


def test_points_are_triangulated_and_the_methods_mean_has_its_own_field():
    px = RIG.project(np.array([[0.0, 0.0, 46.5], [0.0, 0.0, 250.0]]))
    r = triangulate_with_uncertainty(px, RIG, 0.5, method="unscented", thresholds=_thr())
    np.testing.assert_allclose(r.points[:, 2], [46.5, 250.0], rtol=1e-12)  # not the UT's biased mean
    m, C = unscented(RIG.triangulate, px, np.diag([0.25] * 4))
    np.testing.assert_array_equal(r.method_mean, m)
    assert r.method_mean[1, 2] > 1.3 * 250.0  # the UT's mean far out is far off the point (340 m)


def test_inverse_depth_is_a_method():
    px = RIG.project(np.array([[1.0, 0.5, 30.0]]))
    r = triangulate_with_uncertainty(px, RIG, 0.5, method="inverse_depth", thresholds=_thr())
    assert r.method[0] == "inverse_depth" and r.trusted[0]
    np.testing.assert_array_equal(r.method_mean, r.inverse_depth_mean)
    assert r.method_mean[0, 2] == pytest.approx(1 / 30.0)


def test_a_dataframe_is_read_by_column_name_or_refused():
    px = RIG.project(np.array([[1.0, 0.5, 30.0], [-2.0, 0.1, 12.0]]))
    df = pd.DataFrame(px, columns=["uL", "vL", "uR", "vR"])[["uL", "uR", "vL", "vR"]]  # another column order
    r = triangulate_with_uncertainty(df, RIG, 0.5, thresholds=_thr())
    np.testing.assert_allclose(r.points, RIG.triangulate(px), rtol=1e-12)
    with pytest.raises(ValueError, match=r"pixels: a DataFrame needs columns .*missing \['vR'\]"):
        triangulate_with_uncertainty(df.rename(columns={"vR": "v_right"}), RIG, 0.5, thresholds=_thr())


def test_bad_points_are_marked_not_fatal_and_warnings_are_one_line(caplog):
    rng = np.random.default_rng(0)
    px = RIG.project(np.column_stack([np.zeros(40), np.zeros(40), np.geomspace(5, 3000, 40)]))
    px[:, 2] += rng.normal(0, 0.5, 40)
    px[3, 1] = np.nan
    px[5, 2] = px[5, 0] + 1.0  # d < 0
    with caplog.at_level(logging.WARNING, logger="stereo_uq"):
        r = triangulate_with_uncertainty(px, RIG, 0.5, method="gauss_hermite", thresholds=_thr())
    assert r.method[3] == "undefined (non-finite pixels)" and r.method[5] == "undefined (disparity <= 0)"
    assert not r.valid[[3, 5]].any() and np.isnan(r.points[[3, 5]]).all() and not r.trusted[[3, 5]].any()
    expected = np.isfinite(px).all(axis=1) & (px[:, 0] - px[:, 2] > 0)
    assert np.array_equal(r.valid, expected) and np.isfinite(r.cov[r.valid]).all()
    far = r.valid & (r.method == "linearised")  # Gauss-Hermite nodes with d <= 0: linearisation there
    assert far.any()
    lines = [rec for rec in caplog.records if rec.levelno >= logging.WARNING]
    assert len(lines) == 1 and f"at {far.sum()} of 40 points" in lines[0].getMessage()
    empty = triangulate_with_uncertainty(np.zeros((0, 4)), RIG, 0.5, thresholds=_thr())
    assert empty.points.shape == (0, 3) and empty.cov.shape == (0, 3, 3)


def test_errors_name_what_the_user_passed():
    px = RIG.project(np.array([[1.0, 0.5, 30.0]]))
    for cov, needle in ((0.0, "pixel_cov: a pixel sigma must be a finite number > 0"),
                        (np.diag([0.25, 0.25, -0.25, 0.25]), "pixel_cov is not positive definite at point 0"),
                        (np.ones((4, 4)) * 0.25, "pixel_cov is not positive definite"),
                        (np.ones((3, 3)), "pixel_cov must be a sigma in px")):
        with pytest.raises(ValueError, match=needle):
            triangulate_with_uncertainty(px, RIG, cov, thresholds=_thr())
    with pytest.raises(ValueError, match=r"pixels must have shape \(N, 4\)"):
        triangulate_with_uncertainty(np.zeros((2, 3)), RIG, 0.5, thresholds=_thr())
    with pytest.raises(ValueError, match=r"read_calibration\(path\).stereo"):
        triangulate_with_uncertainty(px, {"f": 1}, 0.5, thresholds=_thr())


def test_a_calibration_object_is_accepted_for_its_stereo_rig(tmp_path):
    from testdata import KITTI_00

    from stereo_uq import read_calibration

    (tmp_path / "calib.txt").write_text(KITTI_00)
    cal = read_calibration(tmp_path / "calib.txt")
    px = cal.stereo.project(np.array([[1.0, 0.5, 30.0]]))
    r = triangulate_with_uncertainty(px, cal, 0.5, thresholds=_thr())
    np.testing.assert_allclose(r.points[0], [1.0, 0.5, 30.0], rtol=1e-9)


def test_library_edges_are_answered_not_swallowed(caplog):
    """Issue 28, item 10: per-point sigmas (N,), complex pixels, left and right swapped."""
    rig = RectifiedStereo(**KITTI)
    P = np.array([[1.0, 0.2, 10.0], [-2.0, 0.1, 25.0], [0.5, -0.3, 40.0]])
    px = rig.project(P)
    per_point = triangulate_with_uncertainty(px, rig, np.array([0.3, 0.5, 1.0]), thresholds=_thr())
    for k, s in enumerate((0.3, 0.5, 1.0)):
        one = triangulate_with_uncertainty(px[[k]], rig, s, thresholds=_thr())
        np.testing.assert_allclose(per_point.cov[k], one.cov[0], rtol=1e-12)
    with pytest.raises(ValueError, match="per-point sigmas must be finite numbers > 0 px, got -1.0 at point 1"):
        triangulate_with_uncertainty(px, rig, np.array([0.3, -1.0, 1.0]), thresholds=_thr())
    with pytest.raises(ValueError, match="complex"):
        triangulate_with_uncertainty(px + 1j, rig, 0.5, thresholds=_thr())
    swapped = px[:, [2, 3, 0, 1]]
    with caplog.at_level("WARNING", logger="stereo_uq"):
        res = triangulate_with_uncertainty(swapped, rig, 0.5, thresholds=_thr())
    assert not res.valid.any() and all("left and right swapped?" in m for m in res.method)
    assert "swapped" in caplog.text


@pytest.mark.parametrize("flags, needle", [(["--focal-px", "1e9", "--baseline-m", "1e-9"], "--focal-px = 1e+09 px"),
                                           (["--focal-px", "1400", "--baseline-m", "1000"], "--baseline-m = 1000 m")])
def test_advise_refuses_an_absurd_rig_as_a_calibration_file_would(capsys, flags, needle):
    from stereo_uq.cli.main import main

    assert main(["advise", *flags, "--sigma-px", "0.5"]) == 2
    assert needle in capsys.readouterr().err


def test_points_near_a_depth_edge_are_screened_not_given_a_gaussian():
    """Issue 27, item 8: told each point's edge distance (or given the matcher's map), a point nearer an edge than
    the screening distance is not trusted, says why, and gets no covariance; the others are as without it."""
    px = RIG.project(np.array([[0.0, 0.0, 10.0], [1.0, 0.0, 12.0], [-1.0, 0.5, 15.0]]))
    plain = triangulate_with_uncertainty(px, RIG, 0.3, thresholds=_thr())
    r = triangulate_with_uncertainty(px, RIG, 0.3, thresholds=_thr(), edge_distance_px=[1.5, 8.0, 30.0],
                                     screen_min_edge_px=5.0)
    assert not r.trusted[0] and r.method[0] == "screened (near a depth edge: 1.5 px < 5 px)"
    assert np.isnan(r.cov[0]).all() and np.isnan(r.inverse_depth_cov[0]).all() and np.isfinite(r.points[0]).all()
    np.testing.assert_array_equal(r.cov[1:], plain.cov[1:])
    assert list(r.method[1:]) == list(plain.method[1:]) and r.trusted[1:].all()
    # the same from a disparity map with a depth edge 3 px right of the first point's left pixel
    dmap = np.full((int(2 * RIG.cy) + 10, int(2 * RIG.cx) + 10), 20.0)
    u0 = int(round(px[0, 0]))
    dmap[:, u0 + 3:] = 40.0
    m = triangulate_with_uncertainty(px[:1], RIG, 0.3, thresholds=_thr(), disparity_map=dmap, screen_min_edge_px=5.0)
    assert m.method[0].startswith("screened (near a depth edge: 2 px") and not m.trusted[0]
    with pytest.raises(ValueError, match="need screen_min_edge_px"):
        triangulate_with_uncertainty(px, RIG, 0.3, thresholds=_thr(), edge_distance_px=[1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="edge_distance_px must be 3 numbers"):
        triangulate_with_uncertainty(px, RIG, 0.3, thresholds=_thr(), edge_distance_px=[1.0], screen_min_edge_px=5.0)
