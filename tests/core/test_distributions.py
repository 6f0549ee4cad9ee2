"""core.distributions: scipy.stats' numbers through scipy.special, equal to the last bit (issue 29: the
pipeline stopped importing scipy.stats, so these must not move a single result)."""

import numpy as np
import pytest
from scipy import stats

from stereo_uq.core import distributions as dist

X = np.concatenate([np.linspace(-40, 40, 4001), [-1e-300, 0.0, 1e-300, 1e300, -1e300, 3.7e-9]])
Q = np.concatenate([np.linspace(1e-6, 1 - 1e-6, 2001), [0.5, 0.95, 0.975, 0.99, 0.999999, 1e-12]])


def _same(a, b):
    a, b = np.asarray(a), np.asarray(b)
    assert a.shape == b.shape and a.dtype == b.dtype
    assert np.array_equal(a, b, equal_nan=True), np.max(np.abs(a - b))


@pytest.mark.parametrize("loc,scale", [(0.0, 1.0), (17.3, 0.21), (-2.5, 40.0), (1e3, 1e-3)])
def test_normal_pdf_and_sf_equal_scipy_stats(loc, scale):
    x = loc + scale * X[np.abs(X) < 1e3]
    _same(dist.norm_pdf(x, loc, scale), stats.norm.pdf(x, loc, scale))
    _same(dist.norm_sf(x, loc, scale), stats.norm.sf(x, loc, scale))
    _same(dist.norm_pdf(float(x[123]), loc, scale), stats.norm(loc, scale).pdf(float(x[123])))  # quad's scalar call
    assert float(dist.norm_sf(0.25, loc, scale)) == float(stats.norm.sf(0.25, loc, scale))


def test_normal_cdf_and_ppf_equal_scipy_stats():
    _same(dist.norm_cdf(X), stats.norm.cdf(X))
    _same(dist.norm_ppf(Q), stats.norm.ppf(Q))
    assert dist.norm_ppf(0.975) == stats.norm.ppf(0.975)  # a scalar stays a scalar


@pytest.mark.parametrize("dof", [1, 2, 3, 4, 6])
def test_chi_square_quantiles_equal_scipy_stats(dof):
    _same(dist.chi2_ppf(Q, dof), stats.chi2.ppf(Q, dof))
    assert float(dist.chi2_ppf(0.95, dof)) == float(stats.chi2.ppf(0.95, dof))


@pytest.mark.parametrize("dof", [1.0, 2.5, 3.0, 30.0])
def test_student_t_cdf_equals_scipy_stats(dof):
    _same(dist.t_cdf(X, dof), stats.t.cdf(X, dof))


@pytest.mark.parametrize("n,p", [(1, 0.5), (7, 0.95), (200, 0.5), (200, 0.95), (4096, 0.05), (100000, 0.3)])
def test_binomial_quantiles_equal_scipy_stats(n, p):
    _same(dist.binom_ppf(Q, n, p), stats.binom.ppf(Q, n, p))
    assert float(dist.binom_ppf(0.975, n, p)) == float(stats.binom.ppf(0.975, n, p))


def test_the_closed_forms_hold():
    """Independent of scipy: Phi(0) = 1/2, the 2-dof chi-square quantile is -2 ln(1 - q), the normal density
    integrates to 1 and peaks at 1/sqrt(2 pi)."""
    assert dist.norm_cdf(0.0) == 0.5 and dist.norm_ppf(0.5) == 0.0
    np.testing.assert_allclose(dist.chi2_ppf(Q, 2), -2 * np.log1p(-Q), rtol=1e-12)
    x = np.linspace(-12, 12, 200001)
    np.testing.assert_allclose(np.trapezoid(dist.norm_pdf(x, 0.3, 1.7), x), 1.0, rtol=1e-9)
    assert dist.norm_pdf(0.0) == 1 / np.sqrt(2 * np.pi)
    # the binomial quantile is the smallest count whose cumulative probability reaches q (summed exactly)
    from math import comb

    n, p = 30, 0.37
    cdf = np.cumsum([comb(n, k) * p**k * (1 - p) ** (n - k) for k in range(n + 1)])
    for q in (0.01, 0.025, 0.3, 0.5, 0.975, 0.99):
        assert dist.binom_ppf(q, n, p) == np.argmax(cdf >= q)
