import numpy as np
import pytest

from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.groundtruth.reference import rectified_moments
from stereo_uq.propagation.propagators import gauss_hermite, second_order


def _at(stereo, d_over_sd, sigma=0.5, corr=0.0, X=1.5, Y=-0.7):
    sd = sigma * np.sqrt(2 * (1 - corr))
    Z = stereo.focal_px * stereo.baseline_m / (d_over_sd * sd)
    return stereo.project(np.array([[X, Y, Z]])), pixel_covariance(np.array([sigma]), corr_u=corr, corr_v=0.3)


@pytest.mark.parametrize("d_over_sd,corr", [(10.0, 0.0), (25.0, 0.4)])
def test_reference_matches_plain_monte_carlo(stereo, d_over_sd, corr):
    mu, S = _at(stereo, d_over_sd, corr=corr)
    m_ref, C_ref, p = rectified_moments(stereo, mu, S)
    assert p[0] == pytest.approx(1.0)
    x = np.random.default_rng(4).multivariate_normal(mu[0], S[0], size=2_000_000)
    y = stereo.triangulate(x)
    y = y[np.isfinite(y).all(1)]
    se = y.std(0) / np.sqrt(len(y))
    assert np.all(np.abs(y.mean(0) - m_ref[0]) < 4.5 * se)
    rel = np.diag(np.cov(y.T)) / np.diag(C_ref[0]) - 1
    assert np.all(np.abs(rel) < 4.5 * np.sqrt(3 / len(y))), rel  # var s.e. with mild excess kurtosis


def test_reference_matches_small_noise_expansions(stereo):
    """With s = sigma_d / d: E[Z] = Z (1 + s^2 + 3 s^4 + ...), Var Z = Z^2 s^2 (1 + 8 s^2 + ...);
    the second-order Taylor rule has the mean to O(s^4) but Var Z only to O(s^2) (its s^4 term is 2, not 8)."""
    mu, S = _at(stereo, 200.0)
    m_ref, C_ref, _ = rectified_moments(stereo, mu, S)
    s2 = 1 / 200.0**2
    Z0 = stereo.triangulate(mu)[0, 2]
    assert m_ref[0, 2] == pytest.approx(Z0 * (1 + s2 + 3 * s2**2), rel=1e-12)
    assert C_ref[0, 2, 2] == pytest.approx(Z0**2 * s2 * (1 + 8 * s2), rel=1e-7)  # next term ~ 69 s^4
    m2, C2 = second_order(stereo.triangulate, mu, S, stereo.jacobian, stereo.hessian)
    np.testing.assert_allclose(m_ref, m2, rtol=1e-8)
    assert C2[0, 2, 2] == pytest.approx(Z0**2 * s2 * (1 + 2 * s2), rel=1e-10)


def test_gauss_hermite_converges_to_reference(stereo):
    """Relative error of the depth bias below 1e-6 at d / sigma_d ~ 18, and shrinking with order."""
    mu, S = _at(stereo, 18.0)
    m_ref, C_ref, _ = rectified_moments(stereo, mu, S)
    Z0 = stereo.triangulate(mu)[0, 2]
    bias_ref = m_ref[0, 2] - Z0
    errs = []
    for order in (3, 5, 8, 12):
        m, C = gauss_hermite(stereo.triangulate, mu, S, order=order)
        errs.append(abs((m[0, 2] - Z0) / bias_ref - 1))
    assert errs[-1] < 1e-6, errs
    assert errs[0] > errs[1] > errs[2], errs  # then at rounding level
    np.testing.assert_allclose(C, C_ref, rtol=1e-5)


def test_reference_rejects_non_positive_truncation(stereo):
    mu, S = _at(stereo, 10.0)
    with pytest.raises(ValueError, match="d_min"):
        rectified_moments(stereo, mu, S, d_min=0.0)
