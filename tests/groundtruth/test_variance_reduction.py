"""The control-variate estimator: exact where f is its own Taylor polynomial, unbiased against the quadrature
reference, exactly mergeable, with calibrated standard errors, and falling back to plain where it loses."""

import numpy as np
import pytest

from stereo_uq.geometry.estimand import depth_at_ratio, kept_probability, sigma_disparity_px
from stereo_uq.geometry.models import build_model
from stereo_uq.geometry.noise import pixel_covariance
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth import variance_reduction as vr
from stereo_uq.groundtruth.reference import rectified_moments
from stereo_uq.propagation.propagators import second_order

D_MIN = 0.25
MODEL = build_model("rectified", 718.856, 0.5372, 607.1928, 185.2157)
ST = MODEL.rectified


def _point(ratio, sigma=0.5):
    Z = depth_at_ratio(ST.focal_px, ST.baseline_m, ratio, sigma_disparity_px(sigma))
    return ST.project(np.array([[1.2, -0.4, Z]])), pixel_covariance(np.array([sigma]))


def _cv(mu, cov, n, seed, block=2**13, groups=16, blocks=None):
    f0 = ST.triangulate(mu)
    eq, eqq = vr.taylor_moments(*second_order(ST.triangulate, mu, cov, ST.jacobian, ST.hessian), f0)
    p = kept_probability(ST.disparity(mu), ST.sigma_disparity(cov), D_MIN)
    ps, cs = vr.cv_block_statistics(MODEL.conditioned(D_MIN), ST.jacobian(mu), ST.hessian(mu), mu, cov, n, seed,
                                    block, blocks=blocks)
    return ps, cs, (eq, eqq, f0, p)


def test_antithetic_pairs():
    """Pairs mu +- L z with z the block generator's first ceil(size / 2) normal vectors; an odd block
    drops the last minus sample."""
    from stereo_uq.groundtruth import montecarlo as mc

    blk = list(mc.iter_blocks(np.arange(4.0), np.eye(4) * 4, 20, (3,), 10, blocks=[1]))[0]
    x = blk.antithetic()
    np.testing.assert_allclose(x[:, :5] + x[:, 5:], np.broadcast_to(2 * np.arange(4.0)[:, None], (4, 5)))
    z = np.random.Generator(np.random.PCG64(np.random.SeedSequence([3, 0, 1]))).standard_normal((4, 5))
    np.testing.assert_allclose(x[:, :5], np.arange(4.0)[:, None] + 2 * z, rtol=0, atol=1e-14)
    assert list(mc.iter_blocks(np.zeros(4), np.eye(4), 18, (3,), 9, blocks=[1]))[0].antithetic().shape == (4, 9)


def test_a_quadratic_function_is_estimated_exactly():
    """Where f equals its second-order Taylor polynomial the control variate removes all variance."""
    A = np.array([[0.3, -0.1, 0.2, 0.0], [0.0, 1.0, 0.5, -0.2], [0.1, 0.0, 0.0, 0.4]])
    B = np.random.default_rng(1).normal(size=(3, 4, 4))
    B = B + np.swapaxes(B, 1, 2)
    f = lambda x: x @ A.T + 0.5 * np.einsum("...a,kab,...b->...k", x, B, x)  # noqa: E731
    jac = lambda x: A + np.einsum("kab,...b->...ka", B, x)  # noqa: E731
    hess = lambda x: np.broadcast_to(B, np.shape(x)[:-1] + B.shape)  # noqa: E731
    mu, S = np.array([[0.5, -1.0, 2.0, 0.3]]), pixel_covariance(np.array([0.7]), corr_u=0.4)
    mq, cq = second_order(f, mu, S, jac, hess)
    ps, cs = vr.cv_block_statistics(f, jac(mu), hess(mu), mu, S, 2**14, 5, 2**11)
    res, _ = vr.finalise_cv(ps, cs, *vr.taylor_moments(mq, cq, f(mu)), f(mu), np.ones(1), 8)
    np.testing.assert_allclose(res.mean, mq, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(res.cov, cq, rtol=1e-10, atol=1e-12)
    assert res.mean_se.max() < 1e-12


@pytest.mark.parametrize("ratio", [40.0, 10.0, 5.0, 3.0])
def test_unbiased_against_the_quadrature_reference(ratio):
    mu, cov = _point(ratio)
    ps, cs, t = _cv(mu, cov, 2**19, seed=4, block=2**15)
    res, plain = vr.finalise_cv(ps, cs, *t, 16)
    rm, rc, _ = rectified_moments(ST, mu, cov, d_min=D_MIN)
    assert abs(res.mean[0, 2] - rm[0, 2]) < 4 * res.mean_se[0, 2]
    assert abs(np.sqrt(res.cov[0, 2, 2]) - np.sqrt(rc[0, 2, 2])) < 4 * res.std_se[0, 2]
    np.testing.assert_allclose(res.mean[0], rm[0], rtol=1e-3)
    # the plain moments of the same samples agree too (and carry jackknife errors)
    assert abs(plain.mean[0, 2] - rm[0, 2]) < 4 * plain.mean_se[0, 2]


def test_blocks_merge_exactly_whatever_the_split():
    mu, cov = _point(8.0)
    whole = _cv(mu, cov, 2**16, seed=7)
    parts = [_cv(mu, cov, 2**16, seed=7, blocks=b) for b in (np.arange(0, 3), np.arange(3, 5), np.arange(5, 8))]
    ps = mc.BlockStats.concat([p[0] for p in parts[::-1]])
    cs = vr.CVStats.concat([p[1] for p in parts[::-1]])
    for a, b in ((whole[0], ps), (whole[1], cs)):
        for k in vars(a):
            np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    r1, _ = vr.finalise_cv(whole[0], whole[1], *whole[2], 4)
    r2, _ = vr.finalise_cv(ps, cs, *whole[2], 4)
    np.testing.assert_array_equal(r1.cov, r2.cov)
    with pytest.raises(ValueError, match="more than one part"):
        vr.CVStats.concat([parts[0][1], parts[0][1]])


@pytest.mark.parametrize("estimator", ["plain", "control_variate"])
def test_standard_errors_are_calibrated_over_seeds(estimator):
    """Over 40 seeds at d/sigma_d = 10 the spread of mean(Z) and var(Z) matches the mean reported s.e. within 30 %."""
    mu, cov = _point(10.0)
    est, se = [], []
    for seed in range(40):
        if estimator == "plain":
            r = mc.moments(MODEL.conditioned(D_MIN), mu, cov, 2**15, seed, 2**11, n_groups=16)
        else:
            r, _ = vr.finalise_cv(*(lambda a: (a[0], a[1], *a[2]))(_cv(mu, cov, 2**15, seed, 2**11)), 16)
        est.append([r.mean[0, 2], r.cov[0, 2, 2]])
        se.append([r.mean_se[0, 2], r.cov_se[0, 2, 2]])
    spread, reported = np.std(est, axis=0, ddof=1), np.mean(se, axis=0)
    np.testing.assert_allclose(spread, reported, rtol=0.3)


def test_choose_falls_back_to_plain_where_it_is_more_precise():
    mu, cov = _point(20.0)
    ps, cs, t = _cv(mu, cov, 2**15, seed=1)
    cv, plain = vr.finalise_cv(ps, cs, *t, 8)
    out, used, f_var, f_mean = vr.choose(cv, plain)
    assert used[0] == "control_variate" and f_var[0] > 10 and f_mean[0] > 10
    # swapped roles: the "control variate" is now the less precise one, so plain is kept
    out, used, f_var, _ = vr.choose(plain, cv)
    assert used[0] == "plain" and f_var[0] < 1
    np.testing.assert_array_equal(out.cov, cv.cov)  # the second argument, i.e. the more precise estimate
