"""The ensemble's mixture density (calibration uncertainty) against independent integrals over the rig."""

import numpy as np
import pytest
from scipy.special import logsumexp

from stereo_uq.evaluation.diagnostics import sample_diagnostics
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.groundtruth.density import gaussian_log_density, hellinger_from_sums, hellinger_terms, log_density
from stereo_uq.groundtruth.ensemble import IMPORTANCE_DRAWS, RigEnsemble
from stereo_uq.groundtruth.settings import MonteCarloSettings
from stereo_uq.calibration.rigs import rig_study
from stereo_uq.propagation.calibrated import (NO_CALIBRATION, CalibrationSigmas, augment_inputs, calibrated,
                                              calibration_jacobian, parameter_covariance, triangulate_perturbed,
                                              with_calibration)
from stereo_uq.geometry.models import build_model

RIG = RectifiedStereo(1400.0, 0.3, 700.0, 300.0)
D_MIN = 0.25


def _point(ratio: float, u0: float = 90.0):
    """Mean pixels of a point at d / sigma_d = ratio (sigma 0.5 px on each coordinate) left of centre."""
    d = ratio * np.sqrt(0.5)
    return np.array([RIG.cx + u0, RIG.cy + 20.0, RIG.cx + u0 - d, RIG.cy + 20.0]), 0.25 * np.eye(4)


def _samples(mu, S, sigmas: CalibrationSigmas, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    x = rng.multivariate_normal(mu, S, size=n)
    if sigmas.correlated:  # numpy's own correlated draw, independent of the project's
        theta = rng.multivariate_normal(np.zeros(6), sigmas.covariance, size=n, method="eigh")
    else:
        theta = rng.standard_normal((n, 6)) * sigmas.theta_sigmas
    y = triangulate_perturbed(RIG, x, theta, D_MIN)
    return y[np.isfinite(y).all(axis=1)]


def test_without_calibration_it_is_the_closed_form_density():
    mu, S = _point(4.0)
    y = _samples(mu, S, NO_CALIBRATION, 3000)
    got = RigEnsemble(RIG, NO_CALIBRATION).log_density(mu, S, y, D_MIN)
    np.testing.assert_allclose(got, log_density(RIG, mu, S, y, D_MIN), atol=1e-9)
    iota = np.column_stack([y[:, 0] / y[:, 2], y[:, 1] / y[:, 2], 1 / y[:, 2]])
    got_id = RigEnsemble(RIG, NO_CALIBRATION).log_density(mu, S, iota, D_MIN, "inverse_depth")
    np.testing.assert_allclose(got_id, log_density(RIG, mu, S, iota, D_MIN, "inverse_depth"), atol=1e-9)


def test_focal_and_baseline_mixture_equals_gauss_hermite_over_the_rigs():
    """With focal length and baseline only, the rig given theta is another rectified rig: the mixture is the
    Gauss-Hermite average over (f', b') of the closed-form density (its kept probability does not depend on
    f' or b'), an integral computed without the importance sampler."""
    sig = CalibrationSigmas(sigma_focal_px=6.0, sigma_baseline_m=0.002)
    mu, S = _point(8.0)
    y = _samples(mu, S, sig, 400, seed=1)
    nodes, w = np.polynomial.hermite_e.hermegauss(24)
    logs = [np.log(wf * wb) + log_density(RectifiedStereo(RIG.focal_px + 6.0 * a, RIG.baseline_m + 0.002 * b,
                                                          RIG.cx, RIG.cy), mu, S, y, D_MIN)
            for a, wf in zip(nodes, w) for b, wb in zip(nodes, w)]
    want = logsumexp(np.array(logs), axis=0) - 2 * np.log(w.sum())
    got = RigEnsemble(RIG, sig).log_density(mu, S, y, D_MIN)
    np.testing.assert_allclose(got, want, atol=2e-4)


def test_yaw_mixture_equals_quadrature_over_yaw():
    """Yaw alone: given psi the pixels (uL, v_bar, uR) follow from y in closed form, with |det| = g f^3 b / Z^4;
    the mixture is a dense trapezoid integral over psi (written here independently of the estimator)."""
    sy = 0.03  # degrees: f sigma_psi = 0.73 px, as large as sigma_d
    sig = CalibrationSigmas(sigma_yaw_deg=sy)
    mu, S = _point(6.0)
    y = _samples(mu, S, sig, 300, seed=2)
    s_psi = np.deg2rad(sy)
    psi = np.linspace(-8 * s_psi, 8 * s_psi, 4001)
    f, b, cx, cy = RIG.focal_px, RIG.baseline_m, RIG.cx, RIG.cy
    X, Y, Z = (y[:, k, None] for k in range(3))
    uL, vbar, dstar = cx + f * X / Z, cy + f * Y / Z, f * b / Z
    t = (uL - dstar - cx) / f
    uR = cx + f * np.tan(np.arctan(t) + psi)
    g = (1 + ((uR - cx) / f) ** 2) / (1 + t**2)
    A = np.array([[1.0, 0, 0, 0], [0, 0.5, 0, 0.5], [0, 0, 1.0, 0]])  # (uL, v_bar, uR) = A x
    w = np.stack([np.broadcast_to(uL, uR.shape), np.broadcast_to(vbar, uR.shape), uR], axis=-1)
    log_n = gaussian_log_density(w.reshape(-1, 3), A @ mu, A @ S @ A.T).reshape(uR.shape)
    log_int = log_n + np.log(g * f**3 * b / Z**4) - 0.5 * (psi / s_psi) ** 2 - np.log(np.sqrt(2 * np.pi) * s_psi)
    dens = np.trapezoid(np.exp(log_int), psi, axis=1)
    # the kept probability of the mixture, by the same quadrature over psi and a fine grid over uL
    uLg = mu[0] + np.linspace(-9, 9, 3001) * 0.5
    lim = cx + f * np.tan(np.arctan((uLg[:, None] - D_MIN - cx) / f) + psi[None])  # uR below lim keeps it
    from scipy.stats import norm

    kept_psi = np.trapezoid(norm.pdf(uLg, mu[0], 0.5)[:, None] * norm.cdf(lim, mu[2], 0.5), uLg, axis=0)
    K = np.trapezoid(kept_psi * norm.pdf(psi, 0, s_psi), psi)
    want = np.log(dens) - np.log(K)
    ens = RigEnsemble(RIG, sig)
    np.testing.assert_allclose(ens.kept_probability(mu, S, D_MIN), K, rtol=1e-6)  # a quadrature, not rig draws
    np.testing.assert_allclose(ens.log_density(mu, S, y, D_MIN), want, atol=1e-3)


@pytest.mark.parametrize("ratio, sigma_b", [(12.0, 0.001), (1.5, 0.03)])
def test_every_parameter_the_density_integrates_to_one(ratio, sigma_b):
    """All six parameters (pitch needs the integral over vR): E_g[p / g] = 1 for a wide Gaussian g around the
    point, importance-sampled independently of the estimator's own proposal; near the estimand's edge
    (d / sigma_d 1.5, a 10 % baseline sigma) samples whose rigs barely keep them still get a finite density."""
    sig = CalibrationSigmas(sigma_focal_px=3.0, sigma_baseline_m=sigma_b, sigma_cx_px=1.0, sigma_cy_px=1.0,
                            sigma_yaw_deg=0.02, sigma_pitch_deg=0.05)
    mu, S = _point(ratio)
    y = _samples(mu, S, sig, 20000, seed=3)
    assert np.isfinite(RigEnsemble(RIG, sig).log_density(mu, S, y, D_MIN)).all()
    m, C = y.mean(axis=0), np.cov(y.T) * 2.25
    rng = np.random.default_rng(4)
    g = rng.multivariate_normal(m, C, size=40000)
    ratio = np.exp(RigEnsemble(RIG, sig).log_density(mu, S, g, D_MIN) - gaussian_log_density(g, m, C))
    assert abs(ratio.mean() - 1) < 4 * ratio.std() / np.sqrt(ratio.size) + 2e-3


def test_importance_draws_do_not_bias_the_hellinger_distance():
    """The estimate from the default importance draws agrees with one from 256 far inside the Monte Carlo error."""
    sig = CalibrationSigmas(sigma_focal_px=3.0, sigma_baseline_m=0.001, sigma_cx_px=1.0, sigma_yaw_deg=0.02,
                            sigma_pitch_deg=0.05)
    mu, S = _point(10.0)
    y = _samples(mu, S, sig, 20000, seed=5)
    lq = gaussian_log_density(y, y.mean(axis=0), np.cov(y.T))
    h = [hellinger_from_sums(len(y), *(lambda e: (e.sum(), e @ e))(hellinger_terms(
        lq, RigEnsemble(RIG, sig, draws=J).log_density(mu, S, y, D_MIN)))) for J in (IMPORTANCE_DRAWS, 256)]
    assert abs(h[0][0] - h[1][0]) < 0.1 * h[1][1]


def test_a_tiny_calibration_sigma_leaves_the_hellinger_distance_of_pixel_noise_alone():
    """On the same samples the ensemble's Hellinger distance for a 1e-4 deg yaw equals pixel noise alone's."""
    sig = CalibrationSigmas(sigma_yaw_deg=1e-4)
    mu, S = _point(11.0)
    y = _samples(mu, S, sig, 20000, seed=6)
    from stereo_uq.propagation.calibrated import perturbed_jacobian

    J = perturbed_jacobian(RIG, mu[None], np.zeros(6))[0][:, :4]
    lq = gaussian_log_density(y, triangulate_perturbed(RIG, mu[None], np.zeros(6))[0], J @ S @ J.T)
    sums = lambda e: (e.sum(), e @ e)  # noqa: E731
    both = (RigEnsemble(RIG, sig).log_density(mu, S, y, D_MIN), log_density(RIG, mu, S, y, D_MIN))
    h = [hellinger_from_sums(len(y), *sums(hellinger_terms(lq, lp)))[0] for lp in both]
    assert 0.05 < h[1] < 0.2 and abs(h[0] - h[1]) < 1e-4


def test_diagnostics_judge_an_ensemble_on_its_first_blocks():
    """sample_diagnostics with a RigEnsemble gives a Hellinger distance from the first hellinger_blocks blocks."""
    sig = CalibrationSigmas(sigma_yaw_deg=0.005)
    settings = MonteCarloSettings(1, 8 * 4096, 4096, 8, D_MIN, calibration=sig)
    mu, S = _point(11.0)
    rig_model = build_model("rectified", RIG.focal_px, RIG.baseline_m, RIG.cx, RIG.cy)
    model, mu_a, S_a = calibrated(rig_model, mu[None], S[None], sig)
    plan = settings.plan(mu_a, S_a, (1, 2), np.array([0]), settings.first_blocks(8 * 4096))
    y0 = triangulate_perturbed(RIG, mu[None], np.zeros(6))
    gauss = {"a": (y0, np.diag([0.1, 0.1, 5.0])[None], "cartesian")}
    d = sample_diagnostics(model.conditioned(D_MIN), plan, gauss, exact=RigEnsemble(RIG, sig), d_min_px=D_MIN,
                           hellinger_blocks=2)
    assert d["n_hellinger"][0] <= 2 * 4096 < d["n"][0] and 0 < d["hellinger"]["a"][0] < 1
    with pytest.raises(ValueError, match="importance draws must be an even number"):
        RigEnsemble(RIG, sig, draws=3)

# --- correlated calibration parameters (issue 38: a real calibration's f with b, b with yaw): the ensemble's
# density and kept probability, the linearised propagation and the per-rig draws, against integrals written here


def _corr(pairs):
    R = np.eye(6)
    for (i, j), r in pairs.items():
        R[i, j] = R[j, i] = r
    return R


def test_from_covariance_round_trips_and_refuses_what_is_no_covariance():
    S = np.diag([0.5, 1e-3, 0.4, 0.3, 1e-4, 2e-4]) ** 2
    S[0, 1] = S[1, 0] = 0.6 * 0.5 * 1e-3
    cal = CalibrationSigmas.from_covariance(S)
    np.testing.assert_allclose(cal.covariance, S, rtol=1e-12, atol=0)
    assert cal.correlated and cal.sigma_yaw_deg == pytest.approx(np.degrees(1e-4))
    assert "correlated" in cal.describe()
    assert not CalibrationSigmas.from_covariance(np.diag(np.diag(S))).correlated
    np.testing.assert_allclose(parameter_covariance(cal), S, rtol=1e-12)
    for bad, msg in ((np.eye(5), "must be the \\(6, 6\\) covariance"), (S + np.triu(np.ones((6, 6)), 1) * 1e-3,
                     "not symmetric"), (-np.eye(6), "not positive semi-definite")):
        with pytest.raises(ValueError, match=msg):
            CalibrationSigmas.from_covariance(bad)
    with pytest.raises(ValueError, match="correlation is not a correlation matrix"):
        CalibrationSigmas(sigma_focal_px=1.0, correlation=_corr({(0, 1): 0.9, (0, 2): 0.9, (1, 2): -0.9}))


def test_correlated_focal_and_baseline_mixture_equals_gauss_hermite_over_the_rigs():
    """f and b correlated (rho = 0.8): the mixture is the Gauss-Hermite average over (f', b') = nominal + L z of the
    closed-form density, an integral computed without the importance sampler; ignoring the correlation misses it."""
    sig = CalibrationSigmas(sigma_focal_px=6.0, sigma_baseline_m=0.002, correlation=_corr({(0, 1): 0.8}))
    mu, S = _point(8.0)
    y = _samples(mu, S, sig, 400, seed=1)
    L = np.linalg.cholesky(sig.covariance[:2, :2])
    nodes, w = np.polynomial.hermite_e.hermegauss(24)
    logs = []
    for a, wa in zip(nodes, w):
        for b, wb in zip(nodes, w):
            df, db = L @ np.array([a, b])
            logs.append(np.log(wa * wb) + log_density(RectifiedStereo(RIG.focal_px + df, RIG.baseline_m + db, RIG.cx,
                                                                      RIG.cy), mu, S, y, D_MIN))
    want = logsumexp(np.array(logs), axis=0) - 2 * np.log(w.sum())
    # the importance sampler's error at its default draws is a few 1e-4 at rho = 0.8; with 512 it is below 2e-4
    np.testing.assert_allclose(RigEnsemble(RIG, sig).log_density(mu, S, y, D_MIN), want, atol=1e-3)
    np.testing.assert_allclose(RigEnsemble(RIG, sig, draws=512).log_density(mu, S, y, D_MIN), want, atol=2e-4)
    indep = RigEnsemble(RIG, CalibrationSigmas(sigma_focal_px=6.0, sigma_baseline_m=0.002)).log_density(mu, S, y, D_MIN)
    assert np.max(np.abs(indep - want)) > 50 * 2e-4


def _kept_by_monte_carlo(mu, S, sig: CalibrationSigmas, n: int, seed: int) -> float:
    """The kept share of ``n`` brute-force draws of pixels and (correlated) rigs: K's independent estimate."""
    rng = np.random.default_rng(seed)
    x = rng.multivariate_normal(mu, S, size=n)
    theta = rng.multivariate_normal(np.zeros(6), sig.covariance, size=n, method="eigh")
    return float(np.isfinite(triangulate_perturbed(RIG, x, theta, D_MIN)).all(axis=1).mean())


def test_correlated_kept_probability_against_brute_force():
    """f, cx and yaw correlated: K against plain Monte Carlo over correlated rigs and pixels."""
    sig = CalibrationSigmas(sigma_focal_px=20.0, sigma_cx_px=3.0, sigma_yaw_deg=0.05,
                            correlation=_corr({(0, 4): 0.7, (2, 4): -0.6, (0, 2): -0.3}))
    mu, S = _point(1.2)
    n = 400_000
    kept = _kept_by_monte_carlo(mu, S, sig, n, seed=7)
    K = RigEnsemble(RIG, sig).kept_probability(mu, S, D_MIN)
    # K is a quadrature now (issue 36: 2048 fixed rig draws had left an error of about 1e-3): Monte Carlo's alone
    assert abs(K - kept) < 4 * np.sqrt(kept * (1 - kept) / n)


@pytest.mark.parametrize("sig", [CalibrationSigmas(sigma_yaw_deg=0.056), CalibrationSigmas(sigma_focal_px=14.0),
                                 CalibrationSigmas(sigma_focal_px=14.0, sigma_cx_px=0.3, sigma_yaw_deg=0.03,
                                                   sigma_baseline_m=0.01, sigma_pitch_deg=0.05)])
def test_kept_probability_is_a_converged_quadrature(sig):
    """K's rule has converged (twice the nodes moves it by < 1e-10), and with the yaw alone it is the normal
    probability of the disparity shifted by f psi to within the tan's curvature (~1e-7 at these angles)."""
    from scipy.stats import norm

    mu, S = _point(1.2)
    ens = RigEnsemble(RIG, sig)
    K = ens.kept_probability(mu, S, D_MIN)
    assert abs(ens.kept_probability(mu, S, D_MIN, nodes=48) - K) < 1e-10
    if sig.active == (4,):
        a = (mu[2] - RIG.cx) / RIG.focal_px  # the yaw's offset is f (1 + a^2) psi
        d, sd = mu[0] - mu[2], np.sqrt(S[0, 0] + S[2, 2] + (RIG.focal_px * (1 + a * a) * np.radians(0.056)) ** 2)
        assert abs(K - norm.cdf((d - D_MIN) / sd)) < 1e-5


def test_every_parameter_correlated_the_density_integrates_to_one():
    sig = CalibrationSigmas(sigma_focal_px=3.0, sigma_baseline_m=0.001, sigma_cx_px=1.0, sigma_cy_px=1.0,
                            sigma_yaw_deg=0.02, sigma_pitch_deg=0.05,
                            correlation=_corr({(1, 4): 0.8, (3, 5): -0.5, (0, 1): 0.3}))
    mu, S = _point(12.0)
    y = _samples(mu, S, sig, 20000, seed=3)
    m, C = y.mean(axis=0), np.cov(y.T) * 2.25
    g = np.random.default_rng(4).multivariate_normal(m, C, size=40000)
    ratio = np.exp(RigEnsemble(RIG, sig).log_density(mu, S, g, D_MIN) - gaussian_log_density(g, m, C))
    assert abs(ratio.mean() - 1) < 4 * ratio.std() / np.sqrt(ratio.size) + 2e-3


def test_the_linearised_covariance_with_correlation_is_the_monte_carlo_one_far_out():
    """Linearised propagation on the augmented input (pixels, correlated theta) is J_x S J_x^T + J_t C_t J_t^T,
    which the sample covariance of points drawn with numpy's multivariate normal matches where the problem is
    nearly linear (d / sigma_d = 200)."""
    sig = CalibrationSigmas(sigma_focal_px=2.0, sigma_baseline_m=0.001, sigma_yaw_deg=0.01,
                            correlation=_corr({(1, 4): 0.9, (0, 1): -0.3}))
    mu, S = _point(200.0)
    model = with_calibration(build_model("rectified", RIG.focal_px, RIG.baseline_m, RIG.cx, RIG.cy), sig)
    mu_a, S_a = augment_inputs(mu[None], S[None], sig)
    J = model.jacobian(mu_a)
    C_lin = (J @ S_a @ np.swapaxes(J, 1, 2))[0]
    Jx, Jt = RIG.jacobian(mu[None])[0], calibration_jacobian(RIG, mu[None])[0]
    np.testing.assert_allclose(C_lin, Jx @ S @ Jx.T + Jt @ sig.covariance @ Jt.T, rtol=1e-9)
    y = _samples(mu, S, sig, 400_000, seed=9)
    C_mc = np.cov(y.T)
    assert abs(C_mc[2, 2] / C_lin[2, 2] - 1) < 0.02
    # the correlation of b with yaw changes var(Z) by far more than the Monte Carlo error
    indep = CalibrationSigmas(sigma_focal_px=2.0, sigma_baseline_m=0.001, sigma_yaw_deg=0.01)
    C_ind = Jx @ S @ Jx.T + Jt @ indep.covariance @ Jt.T
    assert abs(C_ind[2, 2] / C_mc[2, 2] - 1) > 0.1


def test_per_rig_draws_have_the_correlated_covariance():
    sig = CalibrationSigmas(sigma_focal_px=2.0, sigma_baseline_m=0.001, sigma_yaw_deg=0.01,
                            correlation=_corr({(1, 4): 0.9}))
    df = rig_study(RIG, [10.0], {"c": 0.5}, sig, rigs=4000, samples=100, seed=(1, 2))  # the draws, not the samples
    t = df[["theta_focal", "theta_baseline", "theta_yaw"]].to_numpy()
    r = np.corrcoef(t.T)
    assert abs(r[1, 2] - 0.9) < 0.02 and abs(r[0, 1]) < 0.06


@pytest.mark.parametrize("sig", [CalibrationSigmas(sigma_yaw_deg=0.2),
                                 CalibrationSigmas(sigma_focal_px=14.0, sigma_cx_px=3.0, sigma_yaw_deg=0.1,
                                                   correlation=_corr({(0, 4): 0.5, (2, 4): -0.4}))])
def test_kept_probability_with_a_yaw_wider_than_the_pixels(sig):
    """A yaw whose offset f sigma_psi is several pixel sigmas: K is integrated in closed form over the yaw (given f and
    cx) instead of over uR, where Gauss-Hermite over the yaw had erred by up to 3e-2 (a step function of it); against
    brute-force Monte Carlo, and converged in the nodes over f and cx."""
    mu, S = _point(3.3)
    n = 1_000_000
    kept = _kept_by_monte_carlo(mu, S, sig, n, seed=11)
    ens = RigEnsemble(RIG, sig)
    K = ens.kept_probability(mu, S, D_MIN)
    assert abs(K - kept) < 4 * np.sqrt(kept * (1 - kept) / n)
    assert abs(ens.kept_probability(mu, S, D_MIN, nodes=12) - K) < 1e-10


def test_kept_probability_rules_agree_where_both_converge():
    """The yaw's offset equal to the pixel sigma, where kept_probability switches rules: closed form over uR
    (Gauss-Hermite over the yaw, many nodes) and closed form over the yaw give the same K."""
    for ratio in (1.2, 2.0, 4.0):
        mu, S = _point(ratio)
        ens = RigEnsemble(RIG, CalibrationSigmas(sigma_yaw_deg=np.degrees(np.sqrt(S[2, 2]) / RIG.focal_px)))
        over_ur = ens.kept_probability(mu, S, D_MIN, nodes=96)  # f sigma_psi = s_r is not above it: this rule
        over_yaw = ens._kept_over_yaw(mu, S, D_MIN, 24)
        assert abs(over_ur - over_yaw) < 1e-9


def _hellinger_to_moment_gaussian(sig, y, mu, S, draws=IMPORTANCE_DRAWS):
    lq = gaussian_log_density(y, y.mean(axis=0), np.cov(y.T))
    lp = RigEnsemble(RIG, sig, draws=draws).log_density(mu, S, y, D_MIN)
    e = hellinger_terms(lq, lp)
    return hellinger_from_sums(len(y), e.sum(), e @ e), lp


def test_a_pitch_with_the_focal_length_drawn_is_inert_and_its_density_converged():
    """Pitch moves the row only: Y = Z eta with eta independent of Z, so scaling the pitch sigma is an affine map of
    the law, and the Hellinger distance to the moment-matched Gaussian is the same at 0.25 and 1 degree (on the same
    draws). With the focal length drawn (2 %) the pitch's row offset f' phi is a product of drawn parameters: a
    proposal linearised at the nominal rig had ``dvL / df`` wrong by phi, heavy-tailed weights, and a distance
    that fell with the pitch by many standard errors (issue 36); the default draws agree with 256 per sample."""
    mu, S = _point(11.0)
    rng = np.random.default_rng(8)
    x = rng.multivariate_normal(mu, S, size=20000)
    e = rng.standard_normal((20000, 6))
    out = []
    for pitch in (0.25, 1.0):
        sig = CalibrationSigmas(sigma_focal_px=0.02 * RIG.focal_px, sigma_pitch_deg=pitch, sigma_yaw_deg=0.01)
        y = triangulate_perturbed(RIG, x, e * sig.theta_sigmas, D_MIN)
        y = y[np.isfinite(y).all(axis=1)]
        (h, se), lp = _hellinger_to_moment_gaussian(sig, y, mu, S)
        out.append((h, se))
        if pitch == 1.0:
            (h256, se256), lp256 = _hellinger_to_moment_gaussian(sig, y, mu, S, draws=256)
            assert np.std(lp - lp256) < 0.01  # per sample: the proposal is nearly the integrand
            assert abs(h - h256) < 0.1 * se256
    (h0, se0), (h1, se1) = out
    assert abs(h1 - h0) < 0.2 * max(se0, se1), (h0, h1, se0)


def test_a_pitch_with_cy_and_the_focal_length_drawn_does_not_depend_on_the_fixed_normals(monkeypatch):
    """With cy drawn too (at its bound, 30 sigma_d) the rows tie cy, the pitch's offset ``f' phi`` and the pixels in
    one ridge, which bends with ``f'`` in the angle: a Gaussian proposal in ``phi`` missed it, and the estimate then
    depended on which fixed normals it drew (issue 36: other seeds moved the mean log p by up to 0.25 at 1 deg on the
    KITTI rig). In the offset the ridge is straight: every seed's four draws agree with 512, and with each other."""
    import stereo_uq.groundtruth.ensemble as ens

    mu, S = _point(11.0)
    sd = np.sqrt(0.5)
    sig = CalibrationSigmas(sigma_focal_px=0.02 * RIG.focal_px, sigma_pitch_deg=1.0, sigma_cy_px=30 * sd,
                            sigma_cx_px=0.25 * sd, sigma_yaw_deg=np.degrees(0.5 * sd / RIG.focal_px))
    y = _samples(mu, S, sig, 2000, seed=3)
    means, default = {}, ens._SEED
    for draws, seed in ((512, 5), (4, default), (4, 1), (4, 2), (4, 3)):
        monkeypatch.setattr(ens, "_SEED", seed)
        means[(draws, seed)] = RigEnsemble(RIG, sig, draws=draws).log_density(mu, S, y, D_MIN).mean()
    ref = means.pop((512, 5))
    # measured: every one within 3e-4 of 512 draws (the proposal in the angle: up to 0.024, its default seed 0.006)
    assert abs(means[(4, default)] - ref) < 0.002, (ref, means)
    assert max(abs(m - ref) for m in means.values()) < 0.005, (ref, means)
