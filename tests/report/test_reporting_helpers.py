"""plotting, labels, methods and illustrate: each against an identity or an independent computation."""

import numpy as np
import pytest
from testdata import KITTI
from scipy import integrate, stats

from stereo_uq.geometry.models import build_model
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.propagation.registry import METHODS
from stereo_uq.propagation.methods import method_call, propagate_points
from stereo_uq.propagation.propagators import PROPAGATORS, linearised, unscented
from stereo_uq.report import labels, plotting
from stereo_uq.report.illustrate import depth_density, depth_illustration


def test_every_method_has_a_label_a_legend_label_a_colour_a_line_style_and_a_marker():
    for m in METHODS:
        assert labels.METHOD_LABELS[m] != m and labels.METHOD_SHORT[m] != m
        assert plotting.method_colour(m) != plotting.method_colour("no such method")
    assert len({plotting.method_linestyle(m) for m in METHODS}) == len(METHODS)  # distinct in greyscale
    assert len({plotting.method_marker(m) for m in METHODS}) == len(METHODS)
    assert labels.method_label("unscented", "alpha=0.001") == "Unscented (UKF) [alpha=0.001]"
    assert labels.short_label("unscented") == labels.METHOD_SHORT["unscented"]


def test_ellipse_points_lie_on_the_mahalanobis_contour():
    C = np.array([[4.0, 1.2], [1.2, 1.0]])
    m = np.array([3.0, -1.0])
    e = plotting.ellipse_points(m, C, r2=5.99, n=64)
    d = e - m
    np.testing.assert_allclose(np.einsum("ij,jk,ik->i", d, np.linalg.inv(C), d), 5.99, rtol=1e-10)


def test_log_errorbars_stop_at_the_axis_floor():
    lo, hi = plotting.log_errorbars([1.0, 0.02, 0.5], [0.5, 0.05, 0.6], floor=0.01)
    np.testing.assert_allclose(lo, [0.5, 0.01, 0.49])
    np.testing.assert_allclose(hi, [0.5, 0.05, 0.6])


def test_subplots_are_the_page_width_and_the_legend_fits(tmp_path):
    plotting.use_style({"text_width_pt": 300.0, "font_size_pt": 10})
    fig, ax = plotting.subplots(1, 1, aspect=0.5)
    for m in METHODS:
        ax.plot([0, 1], [0, 1], label=labels.short_label(m))
    leg = plotting.legend_below(fig, ncol=6)
    fig.canvas.draw()
    assert fig.get_size_inches()[0] == pytest.approx(300.0 / 72.27)
    assert leg.get_window_extent().width <= fig.bbox.width
    plotting.save_figure(fig, tmp_path / "f.pdf", tmp_path / "f.png")
    assert (tmp_path / "f.pdf").read_bytes().startswith(b"%PDF") and (tmp_path / "f.png").stat().st_size > 0
    plotting.use_style(None)
    fig, _ = plotting.subplots()
    assert fig.get_size_inches()[0] == pytest.approx(plotting.DEFAULT_PAGE["text_width_pt"] / 72.27)


def test_method_call_names_the_propagator_and_the_representation():
    model = build_model("rectified", KITTI["focal_px"], KITTI["baseline_m"], KITTI["cx"], KITTI["cy"])
    mu = model.project(np.array([[1.0, 0.2, 30.0], [0.0, 0.0, 12.0]]))
    cov = pixel_covariance(np.full(2, 0.5))
    for m in METHODS:
        fn, func, kw, rep = method_call(model, m, {})
        assert rep == ("inverse_depth" if m == "inverse_depth" else "cartesian")
        if m != "inverse_depth":
            assert fn is PROPAGATORS[m][0] and func is model.triangulate
    fn, func, kw, _ = method_call(model, "unscented", {"alpha": 0.5})
    np.testing.assert_array_equal(fn(func, mu, cov, **kw)[1], unscented(model.triangulate, mu, cov, alpha=0.5)[1])
    fn, func, kw, _ = method_call(model, "inverse_depth")
    m_id, C_id = fn(func, mu, cov, **kw)
    np.testing.assert_allclose(m_id[:, 2], 1 / np.array([30.0, 12.0]), rtol=1e-12)  # rho = 1 / Z at the mean
    with pytest.raises(ValueError, match="unknown method 'ekf'"):
        method_call(model, "ekf")


def test_propagate_points_isolates_undefined_points_and_times_only_when_asked():
    model = build_model("rectified", KITTI["focal_px"], KITTI["baseline_m"], KITTI["cx"], KITTI["cy"])
    mu = model.project(np.array([[0.0, 0.0, 20.0], [0.0, 0.0, 3000.0], [1.0, 0.0, 40.0]]))
    cov = pixel_covariance(np.full(3, 2.0))
    fn, func, kw, _ = method_call(model, "unscented", {"alpha": 1.0, "beta": 2.0, "kappa": 0.0})
    m, C, secs, failure = propagate_points(fn, func, mu, cov, kw, np.array([7, 8, 9]), "UT", repeats=0)
    assert failure[0] == failure[2] == "" and "point 8" in failure[1]
    assert np.isnan(m[1]).all() and np.isnan(secs).all()  # no timing asked: NaN, not a made-up number
    np.testing.assert_array_equal(m[[0, 2]], unscented(func, mu[[0, 2]], cov[[0, 2]])[0])
    _, _, secs, _ = propagate_points(linearised, func, mu, cov, {"jacobian": model.jacobian}, np.arange(3), "lin")
    assert (secs > 0).all()


def test_depth_density_is_the_change_of_variables_and_integrates_to_one():
    fb, D, sd = 386.0, 8.0, 0.7
    total, _ = integrate.quad(depth_density, fb / (D + 12 * sd), fb / 0.05, args=(fb, D, sd), limit=400,
                              points=[fb / D])
    assert total == pytest.approx(1.0, abs=1e-6)
    z = np.array([40.0, 48.25, 60.0])
    np.testing.assert_allclose(depth_density(z, fb, D, sd) * stats.norm.sf(0, D, sd),
                               stats.norm.pdf(fb / z, D, sd) * fb / z**2, rtol=1e-12)


def test_depth_illustration_gaussians_are_the_propagators():
    ill = depth_illustration(KITTI["focal_px"], KITTI["baseline_m"], 0.5, 40.0)
    fb = KITTI["focal_px"] * KITTI["baseline_m"]
    assert ill.mean == pytest.approx(40.0) and ill.std == pytest.approx(40.0**2 / fb * np.sqrt(2) * 0.5)
    np.testing.assert_allclose(ill.tangent[[0, -1]], fb / ill.D - fb / ill.D**2 * (ill.d_grid[[0, -1]] - ill.D))
    ut = depth_illustration(KITTI["focal_px"], KITTI["baseline_m"], 0.5, 40.0, "unscented", 1.0, 2.0, 0.0)
    sd = ut.sd
    pts = ut.D + np.array([0.0, sd, -sd])  # n = 1, lambda = 0: sigma points D, D +- sqrt(1) sigma_d
    np.testing.assert_allclose(np.sort(ut.sigma_d), np.sort(pts), rtol=1e-12)
    z = fb / pts
    mean = 0.5 * (z[1] + z[2])  # W_m0 = 0, W_i = 1/2
    assert ut.mean == pytest.approx(mean, rel=1e-12) and ut.mean > ill.mean  # the UT sees the upward bias


def test_the_runtime_tables_monte_carlo_rate_counts_only_shards_that_draw(tmp_path):
    """Samples per second of the Monte Carlo row: the samples the timed shard jobs drew over their seconds; a
    config whose every scenario is drawn by its metrics job (plan.fused_diagnostics) times no shard and has no
    Monte Carlo row rather than a rate of nothing."""
    import pandas as pd

    from stereo_uq.report.tables import mc_benchmark_rows, runtime_table

    paths = []
    for k, s in enumerate((2.0, 3.0)):
        p = tmp_path / "montecarlo_shard" / "depth" / f"shard-{k}.tsv"
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(f"s\th:m:s\tmax_rss\n{s}\t0:00:0{int(s)}\t100\n")
        paths.append(str(p))
    timings = pd.DataFrame({"method": ["linearised"], "batch_points": [1000], "microseconds_per_point": [0.1]})
    bench = mc_benchmark_rows(paths, {"depth": 10}, {"depth": 1000})
    t = runtime_table(timings, bench, "a machine").set_index("what")
    assert t.loc["Monte Carlo (a shard job)", "mc_samples_per_second"] == 10 * 1000 / 5.0
    assert t.loc["Monte Carlo (a shard job)", "batch_points"] == 5  # points per shard job
    none = runtime_table(timings, mc_benchmark_rows([], {}, {}), "a machine")
    assert list(none["what"]) == list(t.index[:1]) and none["mc_samples_per_second"].isna().all()
