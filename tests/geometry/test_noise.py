"""Pixel noise models drawn in the seeded blocks, each against a closed form."""

import numpy as np
import pytest
from scipy import stats
from testdata import KITTI

from stereo_uq.geometry.noise import GAUSSIAN, NoiseModel, noise_model, pixel_covariance
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.groundtruth import montecarlo as mc

RIG = RectifiedStereo(**KITTI)
MU = RIG.project(np.array([[0.5, 0.2, 30.0]]))
SIGMA = 0.4
COV = pixel_covariance(np.array([SIGMA]))
SD = SIGMA * np.sqrt(2)
N = 400_000


def _disparity_errors(noise, n=N, seed=3, blocks=None):
    """d - D of every sample of the run, in block order, through the block loop."""
    plan = mc.iter_blocks(MU, COV, n, seed, 65536, blocks=blocks, noise=noise)
    D = MU[0, 0] - MU[0, 2]
    return np.concatenate([(x[0] - x[2]) - D for b in plan for x in [b.samples()]])


MODELS = [NoiseModel("student_t", dof=3.0), NoiseModel("student_t", dof=6.0),
          NoiseModel("contaminated", fraction=0.08, outlier_scale=6.0), GAUSSIAN]


def _coverage_1d(noise, k=1.959964):
    """P(|d - D| <= k sigma_d) in closed form."""
    if noise.model == "gaussian":
        return 2 * stats.norm.cdf(k) - 1
    if noise.model == "student_t":
        return 2 * stats.t.cdf(k, noise.dof) - 1
    f, s = noise.fraction, noise.outlier_scale
    return (1 - f) * (2 * stats.norm.cdf(k) - 1) + f * (2 * stats.norm.cdf(k / s) - 1)


@pytest.mark.parametrize("noise", MODELS, ids=lambda m: m.describe())
def test_one_dimensional_coverage_of_the_disparity_is_the_closed_form(noise):
    e = _disparity_errors(noise)
    got = np.mean(np.abs(e) <= 1.959964 * SD)
    want = _coverage_1d(noise)
    assert abs(got - want) < 4 * np.sqrt(want * (1 - want) / e.size), (got, want)
    # and the CDF the density and the estimand use is the one the samples follow
    for t in (-2.5, -0.7, 0.3, 1.8):
        p = noise.disparity_cdf(t)
        assert abs(np.mean(e <= t * SD) - p) < 4 * np.sqrt(p * (1 - p) / e.size)


@pytest.mark.parametrize("noise", MODELS[1:], ids=lambda m: m.describe())
def test_the_disparity_variance_is_the_model_covariance(noise):
    e = _disparity_errors(noise)
    c = noise.variance_factor()
    kurt = stats.kurtosis(e, fisher=False)
    se = np.var(e) * np.sqrt((kurt - 1) / e.size)
    assert abs(np.var(e) - c * SD**2) < 4 * se
    C, which = noise.propagation_covariance(COV)
    np.testing.assert_allclose(RIG.sigma_disparity(C) ** 2, c * SD**2, rtol=1e-12)
    assert which.startswith("covariance")


def test_a_t_without_covariance_propagates_its_scale():
    C, which = NoiseModel("student_t", dof=2.0).propagation_covariance(COV)
    np.testing.assert_array_equal(C, COV)
    assert which.startswith("scale")


def test_the_empirical_model_resamples_the_measured_errors_and_keeps_the_other_pixels_gaussian():
    errors = np.concatenate([np.random.default_rng(1).normal(0, 0.2, 900), np.full(100, 3.0)])  # one-sided tail
    noise = NoiseModel("empirical", errors_px=errors)
    plan = mc.iter_blocks(MU, COV, 200_000, 5, 65536, noise=noise)
    x = np.concatenate([b.samples() for b in plan], axis=1)
    e = (x[0] - x[2]) - (MU[0, 0] - MU[0, 2])
    assert np.isin(np.round(e, 9), np.round(errors, 9)).all()  # d = D + e exactly, e one of the measured
    assert abs(np.mean(e >= 3.0) - 0.1) < 4 * np.sqrt(0.09 / e.size)
    assert abs(np.std(x[0]) - SIGMA) < 0.01 and abs(np.std(x[1]) - SIGMA) < 0.01  # uL, vL Gaussian
    C, _ = noise.propagation_covariance(COV)
    np.testing.assert_allclose(np.cov(x), C[0], atol=0.02)
    assert noise.kept_probability(0.5, SD, 3.3) == pytest.approx(0.1)  # D + e > d_min only for the tail
    with pytest.raises(ValueError, match="no density"):
        noise.log_pdf(np.zeros((1, 3)), np.zeros(3), np.eye(3))


@pytest.mark.parametrize("noise", MODELS[:3] + [NoiseModel("empirical", errors_px=np.linspace(-1, 2, 50))],
                         ids=lambda m: m.model)
def test_every_model_is_bit_identical_across_shards(noise):
    whole = mc.block_statistics(RIG.triangulate, MU, COV, 5 * 8192, 11, 8192, noise=noise)
    parts = [mc.block_statistics(RIG.triangulate, MU, COV, 5 * 8192, 11, 8192, blocks=b, noise=noise)
             for b in ([0, 1], [2, 3, 4])]
    merged = mc.BlockStats.concat(parts)
    for f in ("count", "rejected", "mean", "m2"):
        np.testing.assert_array_equal(getattr(merged, f), getattr(whole, f))
    assert not np.array_equal(whole.mean, mc.block_statistics(RIG.triangulate, MU, COV, 5 * 8192, 11, 8192).mean)


def test_elliptical_log_densities_are_the_published_ones():
    m, C = np.array([1.0, -2.0, 0.5]), np.array([[2.0, 0.3, 0.1], [0.3, 1.0, -0.2], [0.1, -0.2, 0.5]])
    w = np.random.default_rng(0).normal(size=(7, 3)) * 2
    t = NoiseModel("student_t", dof=4.5)
    np.testing.assert_allclose(t.log_pdf(w, m, C), stats.multivariate_t(m, C, df=4.5).logpdf(w), rtol=1e-12)
    c = NoiseModel("contaminated", fraction=0.1, outlier_scale=4.0)
    mix = 0.9 * stats.multivariate_normal(m, C).pdf(w) + 0.1 * stats.multivariate_normal(m, 16 * C).pdf(w)
    np.testing.assert_allclose(c.log_pdf(w, m, C), np.log(mix), rtol=1e-12)
    np.testing.assert_allclose(GAUSSIAN.log_pdf(w, m, C), stats.multivariate_normal(m, C).logpdf(w), rtol=1e-12)


def test_bad_models_are_clear_errors():
    for kw, key in ((dict(model="laplace"), "noise.model"), (dict(model="student_t", dof=0.0), "noise.dof"),
                    (dict(model="contaminated", fraction=1.0), "outlier_fraction"),
                    (dict(model="contaminated", outlier_scale=0.5), "outlier_scale"),
                    (dict(model="empirical"), "at least 10")):
        with pytest.raises(ValueError, match=key):
            NoiseModel(**kw)
    assert noise_model({"model": "student_t", "dof": 3}).dof == 3.0
    with pytest.raises(ValueError, match="Gaussian pixel noise"):
        next(iter(mc.iter_blocks(MU, COV, 100, 1, 50, noise=MODELS[0]))).antithetic()


@pytest.mark.parametrize("noise", MODELS)
def test_a_model_is_rebuilt_from_its_key(noise):
    back = NoiseModel.from_key(noise.key)
    assert back.key == noise.key and back.describe() == noise.describe()
    assert back.variance_factor() == noise.variance_factor()


def test_a_bad_key_is_named():
    for key, what in (("laplace", "laplace"), ("student_t:nu=3", "nu=3"), ("contaminated:fraction=x", "'x'"),
                      ("empirical", "empirical")):
        with pytest.raises(ValueError, match=what):
            NoiseModel.from_key(key)
