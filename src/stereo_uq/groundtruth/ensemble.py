"""The density of a point triangulated by an ensemble of rigs (calibration uncertainty), estimated at samples.

Layer: ground truth. With calibration uncertainty (:mod:`stereo_uq.propagation.calibrated`) every Monte Carlo
sample draws a rig ``theta`` as well as pixels, so the samples' density is the mixture over rigs of the exact
density given the rig:

    p(y) = E_theta[ p(y | theta) 1{d* > d_min} ] / K,     K = E_theta[ P(d* > d_min | theta) ]

with ``d* = uL - uR*`` the corrected disparity the estimand conditions on. Given ``theta`` and the right
pixel's row ``vR``, a point ``y = (X, Y, Z)`` fixes every pixel: ``uL = cx' + f' X / Z``,
``v_bar* = cy' + f' Y / Z``, ``uR* = uL - f' b' / Z``, ``uR = cx' + f' tan(atan((uR* - cx') / f') + psi)``,
``vL = 2 v_bar* - vR*`` (``vR*`` the pitch-corrected row), and the Jacobian of
``(X, Y, Z, vR) -> (uL, vL, uR, vR)`` has ``|det| = 2 g f'^3 b' / Z^4`` with ``g = duR / duR*``. So

    p(y) = (1 / K) int int N(x(y, vR, theta); mu, S) 2 g f'^3 b' / Z^4 1{d* > d_min} N(theta; 0, S_theta) dvR dtheta,

an integral over ``z = (vR, theta_active)`` (one to seven dimensions) of a function that is Gaussian in ``z``
up to the curvature of ``x(y, z)`` (tiny: ``tan``'s over a few milliradians, ``1 / f'``'s over ``sigma_f / f``).

Estimator
---------
Importance sampling with a proposal fitted to each sample: linearising ``x(y, z) ~ x0(y) + G(y) (z - z0)`` makes
the integrand Gaussian in ``z`` with precision ``G^T S^-1 G + diag(0, S_theta^-1)``, linearised at the nominal rig and
again (a second Gauss-Newton step) at that Gaussian's mode where this moves it (products of drawn parameters: the
pitch's row offset ``f' phi`` and the yaw's ``f' psi`` with ``f'`` drawn; issue 36), in coordinates where the pitch,
drawn with the focal length, is its row offset ``f' phi`` (px; the rows then tie cy, that offset and the pixels in a
straight ridge, which bends with ``f'`` in the angle, :attr:`RigEnsemble._offset_column`); ``J`` draws from that Gaussian
(fixed antithetic standard-normal pairs) weighted by integrand / proposal give an unbiased estimate of the
integral at every sample, whose weights are nearly constant because the proposal is nearly the integrand.
Without calibration it is exact for any ``J`` (the integrand is then exactly Gaussian in ``vR``): tested
against :func:`stereo_uq.groundtruth.density.log_density`. The Hellinger estimate built on it
(:func:`stereo_uq.groundtruth.density.hellinger_terms`) is consistent as the samples and ``J`` grow; its bias
from ``sqrt`` of an estimate is of the order of the weights' relative variance over ``J``, tested to lie far
inside the Monte Carlo error. ``K = E_theta[P(d* > d_min | theta)]`` is a deterministic quadrature: only the focal
length, cx and the yaw move the corrected disparity, so it is a tensor Gauss-Hermite rule over those of them that are
drawn (:data:`KEPT_THETA_NODES` nodes each, their marginal covariance) and over ``uL``, of the normal probability of
``uR`` given ``uL`` (issue 36: fixed random rig draws had left an error of about 1e-3 in ``K``, which alone sets the
inverse-depth Gaussian's Hellinger distance near its limit; tested against a finer rule and brute-force Monte
Carlo).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from stereo_uq.geometry.estimand import check_d_min
from stereo_uq.geometry.rectified import RectifiedStereo
from stereo_uq.propagation.calibrated import CalibrationSigmas, corrected_row

__all__ = ["RigEnsemble", "IMPORTANCE_DRAWS", "ENSEMBLE_HELLINGER_SAMPLES", "KEPT_THETA_NODES"]

#: Importance draws per sample (antithetic pairs of fixed standard normals).
IMPORTANCE_DRAWS = 4
#: A second Gauss-Newton step of a sample's proposal (:meth:`RigEnsemble._proposal`) replaces the first where it
#: moves the proposal by more than this, in the first's whitened coordinates (:func:`_proposal_moved`).
PROPOSAL_TOLERANCE = 1e-3
#: The relative sigma (of f and b; the angles' in rad) from which a parameter counts as drawn for the products of
#: drawn parameters (:meth:`RigEnsemble._products_drawn`): the second step is taken only then.
PRODUCT_SIGMA = 1e-6
#: The samples per point (whole blocks from the first) on which the pipeline judges an ensemble's Hellinger
#: distance: the estimate costs a few microseconds a sample, and 65536 samples give it a standard error of a
#: few thousandths near the default limit 0.1.
ENSEMBLE_HELLINGER_SAMPLES = 65536
#: Gauss-Hermite nodes per drawn parameter that moves the corrected disparity (f, cx, yaw) in the kept probability K;
#: and over uL.
KEPT_THETA_NODES, _KEPT_NODES = 24, 32
#: The parameters (indices into PARAMETERS) that move the corrected disparity uL - uR*: f, cx and the yaw.
_DISPARITY_PARAMETERS = (0, 2, 4)
#: Fixed seed of the standard normals above: the estimate is a deterministic function of the samples.
_SEED = 20261217
_LOG_2PI = np.log(2 * np.pi)


def _antithetic_normals(n: int, dim: int, seed: int) -> np.ndarray:
    e = np.random.default_rng(seed).standard_normal((n // 2, dim))
    return np.concatenate([e, -e])


def _proposal_moved(chol, prec, prec2, step) -> np.ndarray:
    """Per sample, whether the second Gauss-Newton step changed the proposal ``N(z_hat, prec^-1)`` (Cholesky factor
    ``chol`` of ``prec``) by more than :data:`PROPOSAL_TOLERANCE`: the largest change of the precision in the whitened
    coordinates, ``|chol^-1 (prec2 - prec) chol^-T|``, or of the mode, ``|chol^T step|``."""
    ci = np.linalg.inv(chol)
    with np.errstate(invalid="ignore", over="ignore"):
        dp = np.abs(ci @ (prec2 - prec) @ np.swapaxes(ci, 1, 2)).max(axis=(1, 2))
        dz = np.abs(np.einsum("sji,sj->si", chol, step)).max(axis=1)
    return np.maximum(dp, dz) > PROPOSAL_TOLERANCE


def _theta6(active, theta_a: np.ndarray) -> np.ndarray:
    t = np.zeros(theta_a.shape[:-1] + (6,))
    t[..., list(active)] = theta_a
    return t


@dataclass(frozen=True)
class RigEnsemble:
    """A nominal rectified rig and the sigmas of its parameters: the mixture density of its points
    (module docstring) via :meth:`log_density`."""

    rig: RectifiedStereo
    sigmas: CalibrationSigmas
    draws: int = IMPORTANCE_DRAWS

    def __post_init__(self):
        if self.draws < 2 or self.draws % 2:
            raise ValueError(f"importance draws must be an even number >= 2, got {self.draws}")

    @property
    def active(self) -> tuple[int, ...]:
        return self.sigmas.active

    def _theta_cov(self) -> tuple[np.ndarray, bool]:
        """The active parameters' covariance and whether they are correlated (else the sigmas' diagonal path,
        bit for bit the independent case's)."""
        act = list(self.active)
        return self.sigmas.covariance[np.ix_(act, act)], self.sigmas.correlated

    def pixels(self, points: np.ndarray, z: np.ndarray):
        """``x (..., 4)``, ``log |det|`` and the support ``d* > 0`` of points ``(..., 3)`` at ``z = (vR, theta_a)``
        ``(..., 1 + k)`` (module docstring)."""
        t = _theta6(self.active, z[..., 1:])
        f, b = self.rig.focal_px + t[..., 0], self.rig.baseline_m + t[..., 1]
        cx, cy = self.rig.cx + t[..., 2], self.rig.cy + t[..., 3]
        X, Y, Z = points[..., 0], points[..., 1], points[..., 2]
        inv_z = 1.0 / Z
        uL, vbar, d = cx + f * X * inv_z, cy + f * Y * inv_z, f * b * inv_z
        vR = z[..., 0]
        uR, g = corrected_row(uL - d, f, cx, -t[..., 4])[:2] if 4 in self.active else (uL - d, 1.0)
        vL = 2 * vbar - (corrected_row(vR, f, cy, t[..., 5])[0] if 5 in self.active else vR)
        with np.errstate(divide="ignore", invalid="ignore"):  # a rig with b' <= 0 is outside the support (d <= 0)
            log_det = np.log(2 * g * f**3 * b) + 4 * np.log(inv_z)
        return np.stack([uL, vL, uR, vR], axis=-1), log_det, d

    def log_density(self, mean_px, cov_px, points, d_min_px: float, representation: str = "cartesian") -> np.ndarray:
        """Estimated log density of the ensemble's accepted points at ``points (S, 3)`` (Cartesian, or
        ``(X/Z, Y/Z, 1/Z)`` for ``representation="inverse_depth"``), for pixels ``N(mean_px (4,), cov_px (4, 4))``;
        ``-inf`` where no rig of the ensemble reaches (``Z <= 0``)."""
        d_min = check_d_min(d_min_px, "d_min_px")
        mu, S = np.asarray(mean_px, dtype=float)[:4], np.asarray(cov_px, dtype=float)[:4, :4]
        P = np.asarray(points, dtype=float)
        if P.ndim != 2 or P.shape[1] != 3:
            raise ValueError(f"points must have shape (S, 3), got {P.shape}")
        if representation == "inverse_depth":
            P = np.column_stack([P[:, 0] / P[:, 2], P[:, 1] / P[:, 2], 1.0 / P[:, 2]])
        elif representation != "cartesian":
            raise ValueError(f"representation must be cartesian or inverse_depth, got {representation!r}")
        out = np.full(len(P), -np.inf)
        ok = P[:, 2] > 0
        if ok.any():
            # K is the same for every block of a point: computed once per (point, estimand)
            kept = _kept_once(self, tuple(mu), tuple(map(tuple, S)), d_min)
            out[ok] = self._log_integral(mu, S, P[ok], d_min) - np.log(kept)
        if representation == "inverse_depth":
            out = out + 4 * np.log(np.where(ok, P[:, 2], 1.0))  # |dy / d iota| = Z^4
        return out

    def _log_integral(self, mu, S, P, d_min) -> np.ndarray:
        """``log`` of the module docstring's double integral at points ``P (S, 3)``, by importance sampling."""
        L = np.linalg.cholesky(S)
        Linv = np.linalg.inv(L)
        sig_t = self.sigmas.theta_sigmas[list(self.active)]
        m = 1 + sig_t.size
        cov_t, corr = self._theta_cov()
        z0 = np.zeros((len(P), m))
        z0[:, 0] = mu[3]
        prec_t = np.linalg.inv(cov_t) if corr else np.diag(1.0 / sig_t**2)
        steps = np.concatenate([[1e-3 * np.sqrt(S[3, 3])], 1e-3 * sig_t])
        off = self._offset_column
        if off is not None:  # the proposal's pitch coordinate is the row offset f' phi (px): its prior at the nominal f
            scale = np.ones(sig_t.size)
            scale[off - 1] = 1.0 / self.rig.focal_px
            steps[off] *= self.rig.focal_px
            prec_t = prec_t * np.outer(scale, scale)
        prec_x = Linv.T @ Linv
        prec, z_hat = self._proposal(mu, prec_x, P, z0, prec_t, steps)
        chol = np.linalg.cholesky(prec)
        if self._products_drawn:
            prec2, z_hat2 = self._proposal(mu, prec_x, P, z_hat, prec_t, steps)
            # where the second mode is a rig that cannot see the point (b' <= 0, or f' b' / Z <= d_min: far outside
            # every rig's reach, of negligible density) the first linearisation was too far off for the second to help
            moved = _proposal_moved(chol, prec, prec2, z_hat2 - z_hat) & self._sees(P, z_hat2, d_min)
            if moved.any():  # a second Gauss-Newton step where the first had not converged
                prec[moved], z_hat[moved] = prec2[moved], z_hat2[moved]
                chol[moved] = np.linalg.cholesky(prec2[moved])
        eps = np.broadcast_to(_antithetic_normals(self.draws, m, _SEED), (len(P), self.draws, m))  # (S, J, m)
        chol_t_inv = np.linalg.inv(np.swapaxes(chol, 1, 2))
        eps, log_trunc = self._truncated(P, z_hat, chol_t_inv, eps, d_min)
        # z = z_hat + chol^-T eps has covariance prec^-1; its log density is log N(eps) + log det(chol)
        z = z_hat[:, None, :] + np.einsum("sij,skj->ski", chol_t_inv, eps)  # (S, J, m)
        log_q = -0.5 * np.sum(eps**2, axis=2) - 0.5 * m * _LOG_2PI - log_trunc[:, None] + np.log(
            np.diagonal(chol, axis1=1, axis2=2)).sum(axis=1)[:, None]
        z, log_jac = self._angles(z)
        x, log_det, d = self.pixels(P[:, None, :], z)
        r = (x - mu) @ Linv.T
        log_px = -0.5 * np.sum(r**2, axis=-1) - np.log(np.diag(L)).sum() - 2 * _LOG_2PI
        if corr:  # the parameters' joint Gaussian: -(1/2) t' C^-1 t - log det(L_t) - (k/2) log 2 pi
            L_t = np.linalg.cholesky(cov_t)
            w = z[..., 1:] @ np.linalg.inv(L_t).T
            log_pt = -0.5 * np.sum(w**2, axis=-1) - np.log(np.diag(L_t)).sum() - 0.5 * sig_t.size * _LOG_2PI
        else:
            log_pt = -0.5 * np.sum((z[..., 1:] / sig_t) ** 2, axis=-1) - np.log(sig_t).sum() - 0.5 * sig_t.size * _LOG_2PI
        log_w = np.where(d > d_min, log_px + log_pt + log_det + log_jac - log_q, -np.inf)
        top = np.max(log_w, axis=1)
        inside = np.isfinite(top)  # False: every draw outside the support (a point no rig of the ensemble keeps)
        safe = np.where(inside, top, 0.0)
        total = np.mean(np.exp(log_w - safe[:, None]), axis=1)
        return np.where(inside, safe + np.log(np.where(inside, total, 1.0)), -np.inf)

    def _proposal(self, mu, prec_x, P, z_lin, prec_t, steps):
        """One Gauss-Newton step of the proposal: the integrand linearised at ``z_lin (S, m)``,
        ``x(y, z) ~ x(y, z_lin) + G (z - z_lin)``, is Gaussian in ``z`` with precision ``G^T S^-1 G + diag(0, S_theta^-1)``
        and mode ``z_hat``; returns both. Linearised at the mode rather than at the nominal rig, ``G`` holds the
        products of drawn parameters (the pitch's row offset ``f' phi`` with ``f'`` drawn) at the values the
        integrand puts its mass on: at the nominal rig it had ``dvL / df`` wrong by ``phi``, and a proposal too narrow in
        ``f`` (weights with heavy tails) where the pitch dominates the row."""
        m = z_lin.shape[1]
        px = lambda z: self.pixels(P, self._angles(z)[0])[0]  # noqa: E731
        x_lin = px(z_lin)
        G = np.empty((len(P), 4, m))
        for j in range(m):
            dz = np.zeros(m)
            dz[j] = steps[j]
            G[:, :, j] = (px(z_lin + dz) - px(z_lin - dz)) / (2 * steps[j])
        GtP = np.swapaxes(G, 1, 2) @ prec_x  # (S, m, 4)
        prec = GtP @ G
        prec[:, 1:, 1:] += prec_t
        rhs = np.einsum("sia,sa->si", GtP, mu - x_lin)
        rhs[:, 1:] -= z_lin[:, 1:] @ prec_t  # the prior's pull towards the nominal rig (0 at the first step)
        return prec, z_lin + np.linalg.solve(prec, rhs[..., None])[..., 0]

    @property
    def _offset_column(self) -> int | None:
        """The column of ``z`` (``1 +`` its place among the active parameters) that holds the pitch as its row offset
        ``f' phi`` (px) rather than the angle, where the focal length and the pitch are both drawn (relative sigmas
        above :data:`PRODUCT_SIGMA`); else None (every coordinate the parameter itself). The right row moves by
        ``f' phi``: in the angle the integrand's ridge along the rows (the pitch's offset against cy and the pixels'
        rows) bends with ``f'``, and a Gaussian proposal misses it (fixed normals of other seeds moved log p by up to
        0.25 at 1 deg with cy at 30 sigma_d); in the offset it is straight."""
        s = self.sigmas
        if not (5 in self.active and 0 in self.active and s.sigma_focal_px / self.rig.focal_px > PRODUCT_SIGMA
                and np.radians(s.sigma_pitch_deg) > PRODUCT_SIGMA):
            return None
        return 1 + self.active.index(5)

    def _angles(self, z: np.ndarray):
        """``(z, log |d z / d z_offset|)``: the proposal's coordinates ``z (..., m)`` as the parameters themselves
        (the pitch's offset ``f' phi`` back to ``phi``, :attr:`_offset_column`) and the log Jacobian ``-log f'`` of
        the change (0, and ``z`` itself, where there is none)."""
        off = self._offset_column
        if off is None:
            return z, 0.0
        f = self.rig.focal_px + z[..., 1 + self.active.index(0)]
        out = z.copy()
        with np.errstate(divide="ignore", invalid="ignore"):  # f' <= 0: outside the support (d <= 0)
            out[..., off] = z[..., off] / f
            return out, -np.log(np.abs(f))

    @property
    def _products_drawn(self) -> bool:
        """Whether the pixels depend on a product of drawn parameters (the focal length with the yaw, the pitch or the
        baseline: ``f' psi``, ``f' phi``, ``f' b'``), the curvature a second Gauss-Newton step follows: the focal
        length's relative sigma and another's above :data:`PRODUCT_SIGMA` (the inert stand-ins of the curves,
        1e-9 and below, are not drawn in this sense)."""
        s = self.sigmas
        others = (np.radians(s.sigma_yaw_deg), np.radians(s.sigma_pitch_deg), s.sigma_baseline_m / self.rig.baseline_m)
        return s.sigma_focal_px / self.rig.focal_px > PRODUCT_SIGMA and max(others) > PRODUCT_SIGMA

    def _sees(self, P, z, d_min) -> np.ndarray:
        """Per sample, whether the rig at ``z (S, m)`` keeps the point: finite, ``f' > 0``, ``b' > 0`` and
        ``f' b' / Z > d_min``."""
        t = _theta6(self.active, z[:, 1:])
        f, b = self.rig.focal_px + t[:, 0], self.rig.baseline_m + t[:, 1]
        with np.errstate(invalid="ignore"):
            return np.isfinite(z).all(axis=1) & (f > 0) & (b > 0) & (f * b > d_min * P[:, 2])

    def _truncated(self, P, z_hat, chol_t_inv, eps, d_min):
        """The proposal's draws moved into the support ``f' b' / Z > d_min`` (a half-space in ``z`` to first order:
        focal length and baseline move the disparity): the component along the constraint's normal is mapped to
        the normal distribution truncated there (by its CDF), the rest kept; returns the draws and the log of the
        proposal's kept mass (0 where no draw can leave the support)."""
        cols = {0: None, 1: None}
        for pos, j in enumerate(self.active):
            if j in cols:
                cols[j] = 1 + pos
        if cols[0] is None and cols[1] is None:
            return eps, np.zeros(len(P))
        from scipy.special import log_ndtr, ndtr, ndtri

        t = _theta6(self.active, z_hat[:, 1:])
        f, b = self.rig.focal_px + t[:, 0], self.rig.baseline_m + t[:, 1]
        c0 = f * b - d_min * P[:, 2]  # c(z) = f' b' - d_min Z > 0 keeps the sample
        grad = np.zeros(z_hat.shape)
        if cols[0] is not None:
            grad[:, cols[0]] = b
        if cols[1] is not None:
            grad[:, cols[1]] = f
        a = np.einsum("sji,sj->si", chol_t_inv, grad)  # c ~ c0 + a . eps in the whitened draws
        norm_a = np.linalg.norm(a, axis=1)
        unit = a / norm_a[:, None]
        lim = -c0 / norm_a  # keep a . eps / |a| > lim
        along = np.einsum("ski,si->sk", eps, unit)
        kept = ndtr(-lim)  # mass of the kept side
        s_new = -ndtri(kept[:, None] * ndtr(-along))  # the quantile of `along`, on the kept side only
        return eps + (s_new - along)[..., None] * unit[:, None, :], log_ndtr(-lim)

    def kept_probability(self, mean_px, cov_px, d_min_px: float, nodes: int = KEPT_THETA_NODES) -> float:
        """``K = E_theta[P(uL - uR* > d_min | theta)]`` by a deterministic rule (module docstring): Gauss-Hermite
        over ``uL`` and over the drawn parameters among f, cx and the yaw (``nodes`` each, their marginal
        covariance; the others do not move ``d*``), with one variable integrated in closed form, the one whose
        spread in px is the larger (the other would make the integrand a steep step): ``uR`` given ``uL``
        (keep while ``uR < h^-1(uL - d_min)``, ``h`` increasing), or the yaw given the rest (keep while
        ``psi > atan((uR - cx') / f') - atan((uL - d_min - cx') / f')``, Gauss-Hermite over ``uR`` too)."""
        from scipy.special import ndtr

        mu, S = np.asarray(mean_px, dtype=float), np.asarray(cov_px, dtype=float)
        slope = S[0, 2] / S[0, 0]
        s_r = np.sqrt(max(S[2, 2] - slope * S[0, 2], 0.0))
        if 4 in self.active and self.rig.focal_px * np.sqrt(self.sigmas.covariance[4, 4]) > s_r:
            return self._kept_over_yaw(mu, S, float(d_min_px), int(nodes))
        t_nodes, t_weights = self._kept_theta([j for j in _DISPARITY_PARAMETERS if j in self.active], int(nodes))
        gh, gw = _normal_rule(_KEPT_NODES)
        uL = mu[0] + np.sqrt(S[0, 0]) * gh  # (n,)
        m_r = mu[2] + slope * (uL - mu[0])
        f, cx = self.rig.focal_px + t_nodes[:, 0:1], self.rig.cx + t_nodes[:, 2:3]
        u_lim = corrected_row(uL[None, :] - d_min_px, f, cx, -t_nodes[:, 4:5])[0]  # uR < u_lim keeps the sample
        p = ndtr((u_lim - m_r[None, :]) / s_r) if s_r > 0 else (m_r[None, :] < u_lim).astype(float)
        return float(t_weights @ (p @ gw))

    def _kept_over_yaw(self, mu, S, d_min_px: float, nodes: int) -> float:
        """:meth:`kept_probability` with the yaw integrated in closed form given f and cx (its conditional normal),
        Gauss-Hermite over ``(uL, uR)`` jointly and over the drawn f and cx."""
        from scipy.special import ndtr

        rest = [j for j in (0, 2) if j in self.active]
        t_nodes, t_weights = self._kept_theta(rest, nodes)
        C = self.sigmas.covariance
        if rest:  # the yaw given f and cx: mean A theta_rest, variance C_yy - A C_ry
            A = np.linalg.solve(C[np.ix_(rest, rest)], C[np.ix_(rest, [4])]).ravel()
            m_psi = t_nodes[:, rest] @ A
            s_psi = np.sqrt(max(C[4, 4] - float(C[4, rest] @ A), 0.0))
        else:
            m_psi, s_psi = np.zeros(1), np.sqrt(C[4, 4])
        gh, gw = _normal_rule(_KEPT_NODES)
        L = np.linalg.cholesky(S[np.ix_([0, 2], [0, 2])])
        e = np.stack(np.meshgrid(gh, gh, indexing="ij"), axis=-1).reshape(-1, 2)
        w = np.outer(gw, gw).ravel()
        uv = mu[[0, 2]] + e @ L.T  # (n^2, 2): uL, uR
        f, cx = self.rig.focal_px + t_nodes[:, 0:1], self.rig.cx + t_nodes[:, 2:3]
        psi_star = np.arctan((uv[None, :, 1] - cx) / f) - np.arctan((uv[None, :, 0] - d_min_px - cx) / f)
        p = ndtr((m_psi[:, None] - psi_star) / s_psi) if s_psi > 0 else (m_psi[:, None] > psi_star).astype(float)
        return float(t_weights @ (p @ w))

    def _kept_theta(self, act: list, nodes: int) -> tuple[np.ndarray, np.ndarray]:
        """The rule's rig nodes ``(M, 6)`` and weights ``(M,)`` (summing to 1) over the parameters ``act`` in their
        marginal covariance; one node at the nominal rig for none."""
        if not act:
            return np.zeros((1, 6)), np.ones(1)
        x, w = _normal_rule(nodes)
        e = np.stack(np.meshgrid(*([x] * len(act)), indexing="ij"), axis=-1).reshape(-1, len(act))
        wt = np.prod(np.stack(np.meshgrid(*([w] * len(act)), indexing="ij"), axis=-1).reshape(-1, len(act)), axis=1)
        t = np.zeros((e.shape[0], 6))
        t[:, act] = e @ np.linalg.cholesky(self.sigmas.covariance[np.ix_(act, act)]).T
        return t, wt


def _normal_rule(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss-Hermite nodes and weights (summing to 1) of the standard normal."""
    x, w = np.polynomial.hermite_e.hermegauss(n)
    return x, w / w.sum()


@functools.lru_cache(maxsize=1024)
def _kept_once(ensemble: RigEnsemble, mean: tuple, cov: tuple, d_min_px: float) -> float:
    """:meth:`RigEnsemble.kept_probability` of one point, cached: the diagnostics ask for it once per block."""
    return ensemble.kept_probability(np.array(mean), np.array(cov), d_min_px)
