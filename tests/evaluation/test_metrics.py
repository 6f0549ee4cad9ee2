import numpy as np
import pytest
from scipy import stats

from stereo_uq.evaluation import metrics as M
from stereo_uq.evaluation.diagnostics import sample_diagnostics
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth.montecarlo import iter_blocks
from stereo_uq.propagation.propagators import linearised, unscented


def _rand_spd(rng, n=5):
    A = rng.normal(size=(n, 3, 3))
    return A @ np.swapaxes(A, 1, 2) + 0.5 * np.eye(3)


def test_identical_gaussians(rng):
    S = _rand_spd(rng)
    mu = rng.normal(size=(5, 3))
    out = M.gaussian_metrics(mu, S, mu, S)
    for k in ("cov_rel_frobenius", "forstner", "kl_mc_method_nats", "kl_method_mc_nats", "mean_err_norm_m"):
        np.testing.assert_allclose(out[k], 0, atol=1e-12)
    for k in ("hellinger", "wasserstein2_m"):  # square roots of rounding-level quantities
        np.testing.assert_allclose(out[k], 0, atol=1e-6)
    np.testing.assert_allclose(out["nees_expected"], 3, rtol=1e-12)


def test_kl_against_monte_carlo_of_log_densities(rng):
    S_a, S_b = _rand_spd(rng, 1)[0], _rand_spd(rng, 1)[0]
    mu_a, mu_b = rng.normal(size=3), rng.normal(size=3)
    x = stats.multivariate_normal(mu_a, S_a).rvs(size=400_000, random_state=1)
    lr = stats.multivariate_normal(mu_a, S_a).logpdf(x) - stats.multivariate_normal(mu_b, S_b).logpdf(x)
    kl = M.kl_divergence(mu_a[None], S_a[None], mu_b[None], S_b[None])[0]
    assert abs(kl - lr.mean()) < 5 * lr.std() / np.sqrt(lr.size)


def test_closed_forms_for_diagonal_gaussians(rng):
    s1, s2 = rng.uniform(0.5, 2, 3), rng.uniform(0.5, 2, 3)
    m1, m2 = rng.normal(size=3), rng.normal(size=3)
    S1, S2 = np.diag(s1**2)[None], np.diag(s2**2)[None]
    # Hellinger: Bhattacharyya coefficient factorises over independent coordinates
    bc = np.prod(np.sqrt(2 * s1 * s2 / (s1**2 + s2**2)) * np.exp(-((m1 - m2) ** 2) / (4 * (s1**2 + s2**2))))
    assert M.hellinger(m1[None], S1, m2[None], S2)[0] == pytest.approx(np.sqrt(1 - bc), rel=1e-10)
    # Wasserstein-2 for commuting covariances
    w2 = np.sum((m1 - m2) ** 2) + np.sum((s1 - s2) ** 2)
    assert M.wasserstein2(m1[None], S1, m2[None], S2)[0] == pytest.approx(np.sqrt(w2), rel=1e-10)
    # Förstner: eigenvalues are the variance ratios
    assert M.forstner(S1, S2)[0] == pytest.approx(np.sqrt(np.sum(np.log(s1**2 / s2**2) ** 2)), rel=1e-10)
    assert M.forstner(2.5 * S2, S2)[0] == pytest.approx(np.sqrt(3) * np.log(2.5), rel=1e-12)


def test_coverage_of_exact_gaussian_is_nominal(stereo):
    A = np.array([[0.01, 0, 0.003, 0], [0, 0.02, 0, 0.01], [0.1, 0, -0.1, 0]])
    f = lambda x: x @ A.T  # noqa: E731  linear: the propagated Gaussian is exact
    mu = np.array([[600.0, 180.0, 580.0, 180.0]])
    S = pixel_covariance(np.array([0.8]))
    m, C = linearised(f, mu, S)
    n = 200_000
    diag = sample_diagnostics(f, iter_blocks(mu, S, n, 4, 2**14),
                              {"lin": (m, C, "cartesian"), "half": (m, 0.25 * C, "cartesian")}, level=0.95)
    se = np.sqrt(0.95 * 0.05 / diag["n"][0])
    assert abs(diag["coverage"]["lin"][0] - 0.95) < 4.5 * se
    # a covariance that is 2x too small in std covers chi2_3(chi2_3^-1(0.95) / 4)
    assert diag["coverage"]["half"][0] == pytest.approx(stats.chi2.cdf(stats.chi2.ppf(0.95, 3) / 4, 3), abs=4.5 * se)


def test_jackknife_standard_errors_are_calibrated(stereo):
    """The jackknife s.e. of the depth error equals the analytic s.e. of the MC mean depth."""
    mu = stereo.project(np.array([[1.0, 0.0, 20.0], [0.0, 0.0, 40.0]]))
    S = pixel_covariance(np.array([0.5, 0.5]))
    res = mc.moments(stereo.triangulate, mu, S, 2**20, seed=2, block_size=2**14, n_groups=32)
    m, C = unscented(stereo.triangulate, mu, S)
    out = M.metrics_with_uncertainty(m, C, res)
    ratio = out["mean_err_z_m_se"] / res.mean_se[:, 2]
    assert np.all((ratio > 0.6) & (ratio < 1.5)), ratio
    assert set(M.METRIC_COLUMNS) | {k + "_se" for k in M.METRIC_COLUMNS} <= set(out)
    assert all(np.isfinite(v).all() for v in out.values())


def test_linearisation_is_overconfident_and_biased_far_away(stereo):
    """Known facts: the linearised depth is biased low and its depth std too small at long range."""
    mu = stereo.project(np.array([[0.0, 0.0, 60.0]]))
    S = pixel_covariance(np.array([0.5]))
    res = mc.moments(stereo.triangulate, mu, S, 2**20, seed=8, block_size=2**15)
    m, C = linearised(stereo.triangulate, mu, S, jacobian=stereo.jacobian)
    out = M.metrics_with_uncertainty(m, C, res)
    assert out["mean_err_z_m"][0] < -10 * out["mean_err_z_m_se"][0]
    assert out["std_ratio_z"][0] < 1 - 5 * out["std_ratio_z_se"][0]


def test_bad_covariance_raises():
    with pytest.raises(ValueError, match="positive definite"):
        M.kl_divergence(np.zeros((1, 3)), -np.eye(3)[None], np.zeros((1, 3)), np.eye(3)[None])
    with pytest.raises(ValueError, match="level"):
        M.chi2_threshold(1.5, 3)


def test_metrics_where_defined_are_nan_exactly_at_undefined_points(stereo):
    P = np.array([[0.5, 0.2, 5.0], [1.0, 0.1, 15.0], [-1.0, 0.3, 30.0]])
    mu, cov = stereo.project(P), pixel_covariance(np.full(3, 0.5))
    res = mc.moments(stereo.triangulate, mu, cov, 4 * 4096, 2, 4096, 4)
    m, C = linearised(stereo.triangulate, mu, cov, jacobian=stereo.jacobian)
    m[1], C[1] = np.nan, np.nan  # the method failed at point 1
    out = M.metrics_where_defined(m, C, res, np.array([True, False, True]))
    ref = M.metrics_with_uncertainty(m[[0, 2]], C[[0, 2]], mc.from_estimates(
        res.mean[[0, 2]], res.cov[[0, 2]], res.mean_se[[0, 2]], res.n_used[[0, 2]], res.n_rejected[[0, 2]],
        res.loo_mean[[0, 2]], res.loo_cov[[0, 2]]))
    assert set(out) == set(ref)
    for k, v in out.items():
        assert np.isnan(v[1]), k
        np.testing.assert_array_equal(v[[0, 2]], ref[k], err_msg=k)  # per point: the others do not change them
