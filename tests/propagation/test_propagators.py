from decimal import Decimal, getcontext

import numpy as np
import pytest
from filterpy.kalman import MerweScaledSigmaPoints, unscented_transform
from testdata import random_points

from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.propagation.propagators import (
    cubature,
    gauss_hermite,
    linearised,
    second_order,
    sigma_points,
    unscented,
    unscented_weights,
)

UT_PARAMS = [(1.0, 2.0, 0.0), (0.5, 2.0, 0.0), (1e-1, 2.0, 1.0), (1e-3, 2.0, 0.0), (1.0, 0.0, 3.0 - 4), (0.3, 1.0, -1.0)]


def _direct_ut(f, mu, S, alpha, beta, kappa):
    """Eqs. 3.8-3.14 for one point, as written, in float64."""
    n = mu.size
    lam = alpha**2 * (n + kappa) - n
    L = np.linalg.cholesky((n + lam) * S)
    X = [mu] + [mu + L[:, i] for i in range(n)] + [mu - L[:, i] for i in range(n)]
    Wm = [lam / (n + lam)] + [1 / (2 * (n + lam))] * (2 * n)
    Wc = [lam / (n + lam) + 1 - alpha**2 + beta] + [1 / (2 * (n + lam))] * (2 * n)
    Y = [f(x) for x in X]
    m = sum(w * y for w, y in zip(Wm, Y))
    C = sum(w * np.outer(y - m, y - m) for w, y in zip(Wc, Y))
    return m, C


def _decimal_ut(stereo, mu, S, alpha, beta, kappa, digits=60):
    """Eqs. 3.8-3.14 for one point, as written, with rectified triangulation, in 60-digit decimals."""
    getcontext().prec = digits
    D = Decimal
    n = 4
    a, b, k = D(repr(alpha)), D(repr(beta)), D(repr(kappa))
    lam = a * a * (n + k) - n
    A = [[D(repr(float(S[i, j]))) * (n + lam) for j in range(n)] for i in range(n)]
    L = [[D(0)] * n for _ in range(n)]
    for i in range(n):  # Cholesky-Banachiewicz
        for j in range(i + 1):
            s = sum(L[i][q] * L[j][q] for q in range(j))
            L[i][j] = (A[i][i] - s).sqrt() if i == j else (A[i][j] - s) / L[j][j]
    m0 = [D(repr(float(v))) for v in mu]
    X = ([m0] + [[m0[r] + L[r][i] for r in range(n)] for i in range(n)]
         + [[m0[r] - L[r][i] for r in range(n)] for i in range(n)])
    f, bl, cx, cy = (D(repr(float(v))) for v in (stereo.focal_px, stereo.baseline_m, stereo.cx, stereo.cy))

    def tri(x):
        d = x[0] - x[2]
        return [(x[0] - cx) * bl / d, ((x[1] + x[3]) / 2 - cy) * bl / d, f * bl / d]

    Y = [tri(x) for x in X]
    Wm = [lam / (n + lam)] + [1 / (2 * (n + lam))] * (2 * n)
    Wc = [lam / (n + lam) + 1 - a * a + b] + [1 / (2 * (n + lam))] * (2 * n)
    m = [sum(w * y[r] for w, y in zip(Wm, Y)) for r in range(3)]
    C = [[sum(w * (y[r] - m[r]) * (y[c] - m[c]) for w, y in zip(Wc, Y)) for c in range(3)] for r in range(3)]
    return np.array([float(v) for v in m]), np.array([[float(v) for v in row] for row in C])


@pytest.fixture
def batch(stereo, rng):
    P = random_points(rng, 25, 3, 80)
    mu = stereo.project(P)
    S = pixel_covariance(rng.uniform(0.2, 1.5, 25), rng.uniform(-0.5, 0.5, 25), rng.uniform(-0.3, 0.3, 25))
    return mu, S


@pytest.mark.parametrize("alpha,beta,kappa", UT_PARAMS)
def test_ut_matches_high_precision_direct_implementation(stereo, batch, alpha, beta, kappa):
    """Including alpha = 1e-3 (W_m0 ~ -1e6), against eqs. 3.8-3.14 evaluated in 60-digit arithmetic.

    Float64 rounding of f itself (eps |y|) is amplified by 1 / (2 alpha^2 n) in the mean, so at
    alpha = 1e-3 the attainable mean accuracy is ~1e-10 relative; the covariance stays at ~1e-8.
    """
    mu, S = batch
    m, C = unscented(stereo.triangulate, mu[:6], S[:6], alpha, beta, kappa)
    mean_rtol = 1e-11 if alpha >= 0.1 else 1e-9
    for i in range(6):
        m_ref, C_ref = _decimal_ut(stereo, mu[i], S[i], alpha, beta, kappa)
        np.testing.assert_allclose(m[i], m_ref, rtol=mean_rtol)
        np.testing.assert_allclose(C[i], C_ref, rtol=1e-7, atol=1e-9 * np.abs(C_ref).max())


def test_ut_matches_filterpy(stereo, batch):
    mu, S = batch
    for alpha, beta, kappa in [(1.0, 2.0, 0.0), (0.5, 2.0, 1.0)]:
        m, C = unscented(stereo.triangulate, mu, S, alpha, beta, kappa)
        pts = MerweScaledSigmaPoints(4, alpha=alpha, beta=beta, kappa=kappa)
        for i in range(0, 25, 5):
            sig = pts.sigma_points(mu[i], S[i])
            mf, Cf = unscented_transform(stereo.triangulate(sig), pts.Wm, pts.Wc)
            np.testing.assert_allclose(m[i], mf, rtol=1e-10)
            np.testing.assert_allclose(C[i], Cf, rtol=1e-7, atol=1e-10)


@pytest.mark.parametrize("alpha", [1.0, 1e-3])
def test_ut_exact_for_affine_functions(rng, alpha):
    A = rng.normal(size=(3, 4))
    c = rng.normal(size=3)
    mu = rng.normal(size=(10, 4)) * 100
    S = pixel_covariance(np.full(10, 0.7), 0.3, -0.2)
    m, C = unscented(lambda x: x @ A.T + c, mu, S, alpha, 2.0, 0.0)
    np.testing.assert_allclose(m, mu @ A.T + c, rtol=1e-12 if alpha == 1 else 1e-9)
    np.testing.assert_allclose(C, A @ S @ A.T, rtol=1e-9, atol=1e-12)


def test_sigma_points_reproduce_mean_and_covariance(batch):
    mu, S = batch
    X = sigma_points(mu, S, alpha=0.7, kappa=1.0)
    _, wm, _ = unscented_weights(4, 0.7, 2.0, 1.0)
    assert X.shape == (25, 9, 4)
    np.testing.assert_allclose(np.einsum("p,npi->ni", wm, X), mu, rtol=1e-12)
    D = X - mu[:, None]
    np.testing.assert_allclose(np.einsum("p,npi,npj->nij", wm[1:], D[:, 1:], D[:, 1:]), S, rtol=1e-10, atol=1e-14)


def test_linearised_is_J_S_Jt(stereo, batch):
    mu, S = batch
    m, C = linearised(stereo.triangulate, mu, S, jacobian=stereo.jacobian)
    J = stereo.jacobian(mu)
    np.testing.assert_allclose(m, stereo.triangulate(mu), rtol=1e-14)
    np.testing.assert_allclose(C, np.einsum("nij,njk,nlk->nil", J, S, J), rtol=1e-12)
    m2, C2 = linearised(stereo.triangulate, mu, S)  # numerical Jacobian
    np.testing.assert_allclose(C2, C, rtol=1e-5, atol=1e-7 * np.abs(C).max())
    # a single (n, n) covariance broadcasts
    m3, C3 = linearised(stereo.triangulate, mu[:3], S[0], jacobian=stereo.jacobian)
    np.testing.assert_allclose(C3, J[:3] @ S[0] @ np.swapaxes(J[:3], 1, 2), rtol=1e-12)


def test_cubature_equals_the_2n_point_rule_written_out(stereo, batch):
    """cubature is computed by the UT(1, 0, 0) kernel; check it against the rule itself: the 2n points
    mu +- sqrt(n) L e_i with weights 1 / (2n), moments taken about their weighted mean."""
    mu, S = batch
    mc, Cc = cubature(stereo.triangulate, mu, S)
    n = mu.shape[1]
    L = np.linalg.cholesky(S)
    cols = np.sqrt(n) * np.swapaxes(L, 1, 2)
    Y = stereo.triangulate(np.concatenate([mu[:, None] + cols, mu[:, None] - cols], axis=1))  # (N, 2n, 3)
    m = Y.mean(axis=1)
    D = Y - m[:, None]
    np.testing.assert_allclose(mc, m, rtol=1e-12)
    np.testing.assert_allclose(Cc, np.einsum("npi,npj->nij", D, D) / (2 * n), rtol=1e-9, atol=1e-14)
    with pytest.raises(ValueError, match="cubature points of point"):
        far = stereo.project(np.array([[0.0, 0.0, 2000.0]]))
        cubature(stereo.triangulate, far, np.eye(4) * 4.0)


def test_second_order_reproduces_depth_bias(stereo, rng):
    P = random_points(rng, 20, 3, 80)
    mu = stereo.project(P)
    S = pixel_covariance(np.full(20, 0.8), 0.2)
    m, C = second_order(stereo.triangulate, mu, S, stereo.jacobian, stereo.hessian)
    d = stereo.disparity(mu)
    sd2 = S[:, 0, 0] + S[:, 2, 2] - 2 * S[:, 0, 2]
    np.testing.assert_allclose(m[:, 2], P[:, 2] * (1 + sd2 / d**2), rtol=1e-9)
    # covariance of Z: (fb)^2 var(1/d) to second order = Z^2 sd2/d^2 (1 + 2 sd2/d^2)
    np.testing.assert_allclose(C[:, 2, 2], P[:, 2] ** 2 * sd2 / d**2 * (1 + 2 * sd2 / d**2), rtol=1e-9)


def test_gauss_hermite_converges_in_one_dimension():
    """E[1/d] for d ~ N(D, s^2), D/s = 18, against adaptive quadrature."""
    from scipy import integrate, stats

    D, s = 18.0, 1.0
    exact = integrate.quad(lambda x: stats.norm.pdf(x, D, s) / x, D - 12 * s, D + 12 * s, epsabs=0, epsrel=1e-13)[0]
    errs = []
    for order in (3, 5, 9, 15):
        m, _ = gauss_hermite(lambda x: 1.0 / x, np.array([[D]]), np.array([[s * s]]), order=order)
        errs.append(abs(m[0, 0] - exact))
    assert errs[-1] < 1e-12 * exact and errs == sorted(errs, reverse=True)


def test_propagator_errors(stereo, batch):
    mu, S = batch
    with pytest.raises(ValueError, match="n \\+ lambda"):
        unscented(stereo.triangulate, mu, S, alpha=1.0, kappa=-4.0)
    with pytest.raises(ValueError, match="alpha"):
        unscented(stereo.triangulate, mu, S, alpha=0.0)
    bad = S.copy()
    bad[3] = np.diag([1.0, 1.0, 1.0, -1.0])
    with pytest.raises(ValueError, match=r"cov\[3\] is not positive definite"):
        unscented(stereo.triangulate, mu, bad)
    with pytest.raises(ValueError, match="not symmetric"):
        linearised(stereo.triangulate, mu[:1], np.triu(np.ones((4, 4))) + np.eye(4))
    with pytest.raises(ValueError, match="mean"):
        linearised(stereo.triangulate, np.zeros((2, 2, 4)), S[0])
    with pytest.raises(ValueError, match="4 rows"):
        unscented(stereo.triangulate, mu[:4], S[:5])
    far = stereo.project(np.array([[0.0, 0.0, 900.0]]))
    with pytest.raises(ValueError, match="not finite at the sigma points of point"):
        unscented(stereo.triangulate, far, np.eye(4) * 4.0, alpha=1.0, kappa=10.0)


def test_chunking_is_invisible(stereo, rng):
    from stereo_uq.core.cholesky import CHUNK

    N = CHUNK + 7
    P = random_points(rng, N, 3, 80)
    mu = stereo.project(P)
    S = pixel_covariance(rng.uniform(0.2, 1.5, N), rng.uniform(-0.5, 0.5, N))
    m, C = unscented(stereo.triangulate, mu, S)
    m_tail, C_tail = unscented(stereo.triangulate, mu[-7:], S[-7:])
    np.testing.assert_array_equal(m[-7:], m_tail)
    np.testing.assert_array_equal(C[-7:], C_tail)
    ml, Cl = linearised(stereo.triangulate, mu, S, jacobian=stereo.jacobian)
    np.testing.assert_allclose(Cl[-7:], linearised(stereo.triangulate, mu[-7:], S[-7:], jacobian=stereo.jacobian)[1])
    bad = S.copy()
    bad[CHUNK + 3, 0, 0] = -1.0
    for fn in (unscented, linearised):
        with pytest.raises(ValueError, match=rf"cov\[{CHUNK + 3}\] is not positive definite"):
            fn(stereo.triangulate, mu, bad)


def test_ut_of_functions_that_return_views_or_more_outputs(rng, batch):
    """func may return a view of its input (the sigma points' memory is reused for deviations only
    when it does not) or more outputs than inputs (m > n)."""
    mu, S = batch
    m, C = unscented(lambda x: x, mu, S, 0.5, 2.0, 0.0)
    np.testing.assert_allclose(m, mu, rtol=1e-13)
    np.testing.assert_allclose(C, S, rtol=1e-10, atol=1e-13)

    def wide(x):
        return np.concatenate([np.sin(x / 50.0), (x[..., :2] / 100.0) ** 2], axis=-1)  # (..., 6)

    m, C = unscented(wide, mu, S, 0.7, 2.0, 1.0)
    assert m.shape == (25, 6) and C.shape == (25, 6, 6)
    for i in range(25):
        m_ref, C_ref = _direct_ut(wide, mu[i], S[i], 0.7, 2.0, 1.0)
        np.testing.assert_allclose(m[i], m_ref, rtol=1e-10, atol=1e-14)
        np.testing.assert_allclose(C[i], C_ref, rtol=1e-7, atol=1e-10 * np.abs(C_ref).max())


def test_non_finite_moments_are_an_error():
    """Finite function values whose deviations overflow, or an infinite Jacobian: an error, not inf/NaN."""
    mu, S = np.array([[-5.0], [0.9]]), np.array([[1.0]])
    with pytest.raises(ValueError, match=r"unscented moments are not finite \(overflow\) at point\(s\) \[1\]"):
        unscented(lambda x: np.where(x > 0, 1.7e308 * np.tanh(x), x), mu, S)
    with pytest.raises(ValueError, match=r"linearised moments are not finite \(a non-finite Jacobian.*point\(s\) \[1\]"):
        linearised(np.sin, mu, S, jacobian=lambda x: np.where(x > 0.5, np.inf, np.cos(x))[..., None])


def test_layout_of_inputs_and_results_does_not_change_results(stereo, batch):
    """pixel_covariance stores covariances coordinate-major and the propagators return results stored
    that way; a C-ordered copy of the input gives bit-identical results, whose shapes are as documented."""
    mu, S = batch
    assert not S.flags.c_contiguous and np.moveaxis(S, 0, -1).flags.c_contiguous
    for fn, kw in ((unscented, {}), (linearised, {"jacobian": stereo.jacobian})):
        m1, C1 = fn(stereo.triangulate, mu, S, **kw)
        m2, C2 = fn(stereo.triangulate, np.ascontiguousarray(mu), np.ascontiguousarray(S), **kw)
        assert m1.shape == (25, 3) and C1.shape == (25, 3, 3)
        np.testing.assert_array_equal(m1, m2)
        np.testing.assert_array_equal(C1, C2)
        np.testing.assert_array_equal(C1, np.swapaxes(C1, 1, 2))
