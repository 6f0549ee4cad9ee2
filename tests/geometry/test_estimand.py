"""The declared estimand, the exact density of rectified triangulation, and the moment-free Hellinger distance."""

import numpy as np
import pytest
from scipy import stats

from stereo_uq.core.numdiff import central_jacobian
from stereo_uq.evaluation.diagnostics import coverage_se, sample_diagnostics
from stereo_uq.geometry.estimand import depth_at_ratio, kept_probability, sigma_disparity_px, to_inverse_depth
from stereo_uq.geometry.models import build_model
from stereo_uq.geometry.noise import NoiseModel, pixel_covariance
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth.density import gaussian_log_density, hellinger_from_sums, hellinger_terms, log_density
from stereo_uq.groundtruth.montecarlo import iter_blocks
from stereo_uq.groundtruth.reference import rectified_moments
from stereo_uq.propagation.propagators import linearised

D_MIN = 0.25


def _point(stereo, d_over_sd, sigma=0.5, corr=0.0, X=1.5, Y=-0.7):
    Z = depth_at_ratio(stereo.focal_px, stereo.baseline_m, d_over_sd, sigma_disparity_px(sigma, corr))
    return stereo.project(np.array([[X, Y, Z]])), pixel_covariance(np.array([sigma]), corr_u=corr)


def test_sigma_d_and_depth_helpers(stereo):
    cov = pixel_covariance(np.array([0.5, 0.7]), corr_u=np.array([0.0, 0.4]))
    np.testing.assert_allclose(sigma_disparity_px(np.array([0.5, 0.7]), np.array([0.0, 0.4])),
                               stereo.sigma_disparity(cov), rtol=1e-15)
    mu, S = _point(stereo, 7.0)
    assert stereo.disparity(mu)[0] / stereo.sigma_disparity(S)[0] == pytest.approx(7.0, rel=1e-12)
    with pytest.raises(ValueError, match="corr_u"):
        sigma_disparity_px(0.5, 1.0)


def test_conditioned_triangulation_rejects_exactly_the_small_disparities(stereo):
    px = stereo.project(np.array([[0.0, 0.0, 10.0]])).repeat(4, axis=0)
    px[:, 2] = px[:, 0] - np.array([0.1, 0.25, 0.2500001, 3.0])  # disparities
    y = build_model("rectified", stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy).conditioned(D_MIN)(px)
    assert np.isnan(y[:2]).all() and np.isfinite(y[2:]).all()
    np.testing.assert_array_equal(y[2:], stereo.triangulate(px[2:]))
    # the other geometries condition on the rectified disparity too
    verged = build_model("verged_rectified", stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy, vergence_deg=2.0)
    far = verged.project(np.array([[0.0, 0.0, 20.0], [0.0, 0.0, 3000.0]]))  # d = 19 px and 0.13 px
    assert np.isfinite(verged.conditioned(D_MIN)(far)[0]).all() and np.isnan(verged.conditioned(D_MIN)(far)[1]).all()


def test_rejected_fraction_is_the_closed_form_mass_below_d_min(stereo):
    mu, S = _point(stereo, 3.0)
    res = mc.moments(build_model("rectified", stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy)
                     .conditioned(D_MIN), mu, S, 2**20, seed=3, block_size=2**16)
    p = 1 - kept_probability(stereo.disparity(mu), stereo.sigma_disparity(S), D_MIN)[0]
    assert res.rejected_fraction[0] == pytest.approx(p, abs=4 * np.sqrt(p * (1 - p) / 2**20))
    assert p == pytest.approx(stats.norm.cdf(D_MIN, stereo.disparity(mu)[0], stereo.sigma_disparity(S)[0]), rel=1e-12)


def test_inverse_depth_is_linear_and_matches_triangulation(stereo, rng):
    X = np.column_stack([rng.uniform(-5, 5, 50), rng.uniform(-2, 2, 50), rng.uniform(2, 200, 50)])
    px = stereo.project(X) + rng.normal(0, 0.5, (50, 4))
    np.testing.assert_allclose(stereo.inverse_depth(px), to_inverse_depth(stereo.triangulate(px)), rtol=1e-12,
                               atol=1e-15)
    np.testing.assert_allclose(stereo.inverse_depth_jacobian(px), central_jacobian(stereo.inverse_depth, px),
                               rtol=1e-7, atol=1e-12)
    # defined beyond infinity (d <= 0), where Cartesian triangulation is not
    px[0, 2] = px[0, 0] + 1.0
    assert np.isfinite(stereo.inverse_depth(px[:1])).all() and np.isnan(stereo.triangulate(px[:1])).all()


def _grid(stereo, mu, S, n_z=600, n_xy=60):
    """A brute-force tensor grid in (X, Y, Z) covering the estimand's support: Z from the near tail to
    f b / d_min (log-spaced), X and Y within +-8 conditional standard deviations at each Z. At these points
    600 x 60 x 60 nodes integrate the density to 1 within 1e-8 and give the Hellinger distance that a grid
    eight times as fine gives to six digits."""
    f, b = stereo.focal_px, stereo.baseline_m
    md, sd = stereo.disparity(mu)[0], stereo.sigma_disparity(S)[0]
    z = np.geomspace(f * b / (md + 9 * sd), f * b / D_MIN, n_z)
    su = np.sqrt(S[0, 0, 0]) / f  # std of X/Z and Y/Z (dimensionless), generous
    a0, b0 = (mu[0, 0] - stereo.cx) / f, (0.5 * (mu[0, 1] + mu[0, 3]) - stereo.cy) / f
    t = np.linspace(-8, 8, n_xy)
    Zg, Ta, Tb = np.meshgrid(z, t, t, indexing="ij")
    Xg, Yg = (a0 + Ta * su) * Zg, (b0 + Tb * su) * Zg
    # cell volume of the (log z, t, t) grid mapped to (X, Y, Z): dZ dX dY = Z dlogz * (su Z dt)^2
    dlogz, dt = np.log(z[1] / z[0]), t[1] - t[0]
    vol = Zg * dlogz * (su * Zg * dt) ** 2
    pts = np.column_stack([Xg.ravel(), Yg.ravel(), Zg.ravel()])
    return pts, vol.ravel()


@pytest.mark.parametrize("d_over_sd", [5.0, 12.0])
def test_exact_density_integrates_to_one_and_its_hellinger_matches_quadrature(stereo, d_over_sd):
    mu, S = _point(stereo, d_over_sd, X=0.8, Y=0.3)
    pts, vol = _grid(stereo, mu, S)
    lp = log_density(stereo, mu[0], S[0], pts, D_MIN)
    assert np.sum(np.exp(lp) * vol) == pytest.approx(1.0, abs=2e-4)
    # Hellinger to the linearised Gaussian: the sample estimator against the same brute-force quadrature
    m, C = linearised(stereo.triangulate, mu, S, jacobian=stereo.jacobian)
    bc = np.sum(np.exp(0.5 * (lp + gaussian_log_density(pts, m[0], C[0]))) * vol)
    h_quad = np.sqrt(1 - bc)
    model = build_model("rectified", stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy)
    d = sample_diagnostics(model.conditioned(D_MIN), iter_blocks(mu, S, 2**19, 1, 2**16),
                           gaussians={"lin": (m, C, "cartesian")}, exact=stereo, d_min_px=D_MIN)
    h, se = d["hellinger"]["lin"][0], d["hellinger_se"]["lin"][0]
    assert abs(h - h_quad) < 4 * se + 2e-4, (h, h_quad, se)
    assert 0.02 < h_quad < 0.5  # a real, non-trivial distance at these points


def test_inverse_depth_gaussian_is_exact_up_to_the_truncation(stereo):
    """H^2 = 1 - sqrt(P(d > d_min)) exactly: the inverse-depth Gaussian is the untruncated exact law."""
    mu, S = _point(stereo, 3.0)
    m, C = linearised(stereo.inverse_depth, mu, S, jacobian=stereo.inverse_depth_jacobian)
    model = build_model("rectified", stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy)
    d = sample_diagnostics(model.conditioned(D_MIN), iter_blocks(mu, S, 2**17, 2, 2**15),
                           gaussians={"id": (m, C, "inverse_depth")}, exact=stereo, d_min_px=D_MIN)
    kept = kept_probability(stereo.disparity(mu), stereo.sigma_disparity(S), D_MIN)[0]
    assert d["hellinger"]["id"][0] == pytest.approx(np.sqrt(1 - np.sqrt(kept)), rel=1e-6)
    # its coverage on the conditioned samples: the ellipsoid's mass inside d > d_min over P(d > d_min)
    inside = stats.chi2.ppf(0.95, 3)
    z = np.random.default_rng(0).standard_normal((2_000_000, 3))
    w = (m[0] + z @ np.linalg.cholesky(C[0]).T)
    keep = w[:, 2] * stereo.focal_px * stereo.baseline_m > D_MIN
    expect = np.mean((np.einsum("ij,ij->i", z, z) <= inside) & keep) / np.mean(keep)
    assert d["coverage"]["id"][0] == pytest.approx(expect, abs=4 * coverage_se(expect, d["n"][0]))


def test_hellinger_standard_errors_are_calibrated(stereo):
    """Over 24 seeds the spread of the estimates matches the reported standard error within 30 %."""
    mu, S = _point(stereo, 8.0)
    m, C = linearised(stereo.triangulate, mu, S, jacobian=stereo.jacobian)
    model = build_model("rectified", stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy)
    hs, ses = [], []
    for seed in range(24):
        d = sample_diagnostics(model.conditioned(D_MIN), iter_blocks(mu, S, 2**14, seed, 2**14),
                               gaussians={"lin": (m, C, "cartesian")}, exact=stereo, d_min_px=D_MIN)
        hs.append(d["hellinger"]["lin"][0])
        ses.append(d["hellinger_se"]["lin"][0])
    assert np.std(hs, ddof=1) == pytest.approx(np.mean(ses), rel=0.3)


def test_hellinger_terms_and_sums():
    e = hellinger_terms(np.log([0.25, 1.0]), np.zeros(2))
    np.testing.assert_allclose(e, [-0.5, 0.0])
    h, se = hellinger_from_sums(2, e.sum(), (e * e).sum())
    assert h == pytest.approx(0.5) and se > 0
    with pytest.raises(ValueError, match="exact log density"):
        hellinger_terms(np.zeros(1), np.array([-np.inf]))


def test_reference_and_monte_carlo_agree_on_the_estimand_at_the_trust_boundary(stereo):
    """At d/sigma_d = 5, where plain moments do not exist, the MC mean and std of Z on the estimand agree with
    the quadrature reference of the same estimand within 4 MC standard errors."""
    mu, S = _point(stereo, 5.0)
    model = build_model("rectified", stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy)
    res = mc.moments(model.conditioned(D_MIN), mu, S, 2**21, seed=9, block_size=2**16)
    rm, rc, kept = rectified_moments(stereo, mu, S, d_min=D_MIN)
    assert abs(res.mean[0, 2] - rm[0, 2]) < 4 * res.mean_se[0, 2]
    assert abs(np.sqrt(res.cov[0, 2, 2]) - np.sqrt(rc[0, 2, 2])) < 4 * res.std_se[0, 2]
    assert res.std_se[0, 2] < 0.02 * np.sqrt(rc[0, 2, 2])  # and the estimand makes it precise


@pytest.mark.parametrize("noise", [NoiseModel("student_t", dof=4.0), NoiseModel("contaminated", fraction=0.1,
                                                                                   outlier_scale=3.0)],
                         ids=lambda m: m.model)
def test_exact_density_of_an_elliptical_noise_model_and_its_hellinger(stereo, noise):
    """Under t and contaminated pixel noise the exact density integrates to one (a wider grid: the tails),
    and the block loop's Hellinger estimate equals brute-force quadrature."""
    mu, S = _point(stereo, 20.0, X=0.8, Y=0.3)
    f, b = stereo.focal_px, stereo.baseline_m
    md, sd = stereo.disparity(mu)[0], stereo.sigma_disparity(S)[0]
    z = np.geomspace(f * b / (md + 40 * sd), f * b / D_MIN, 700)
    su = np.sqrt(S[0, 0, 0]) / f
    a0, b0 = (mu[0, 0] - stereo.cx) / f, (0.5 * (mu[0, 1] + mu[0, 3]) - stereo.cy) / f
    u = np.linspace(-3.5, 3.5, 81)  # X/Z and Y/Z on a sinh grid: fine in the core, out to +-50 sigma
    t, dt = 1.5 * np.sinh(u), 1.5 * np.cosh(u) * (u[1] - u[0])
    Zg, Ta, Tb = np.meshgrid(z, t, t, indexing="ij")
    _, Da, Db = np.meshgrid(z, dt, dt, indexing="ij")
    pts = np.column_stack([((a0 + Ta * su) * Zg).ravel(), ((b0 + Tb * su) * Zg).ravel(), Zg.ravel()])
    vol = (Zg * np.log(z[1] / z[0]) * (su * Zg) ** 2 * Da * Db).ravel()
    lp = log_density(stereo, mu[0], S[0], pts, D_MIN, noise=noise)
    assert np.sum(np.exp(lp) * vol) == pytest.approx(1.0, abs=5e-3)
    C_prop, _ = noise.propagation_covariance(S)
    m, C = linearised(stereo.triangulate, mu, C_prop, jacobian=stereo.jacobian)
    h_quad = np.sqrt(1 - np.sum(np.exp(0.5 * (lp + gaussian_log_density(pts, m[0], C[0]))) * vol))
    model = build_model("rectified", f, b, stereo.cx, stereo.cy)
    d = sample_diagnostics(model.conditioned(D_MIN), iter_blocks(mu, S, 2**18, 1, 2**16, noise=noise),
                           gaussians={"lin": (m, C, "cartesian")}, exact=stereo, d_min_px=D_MIN)
    h, se = d["hellinger"]["lin"][0], d["hellinger_se"]["lin"][0]
    assert abs(h - h_quad) < 4 * se + 5e-3, (h, h_quad, se)
    assert h_quad > 0.05  # the Gaussian of the model's covariance is far from a heavy-tailed law
