"""Statistics that need the Monte Carlo samples themselves: coverage, the exact Hellinger distance,
depth quantiles and inverse-depth moments.

The first ``ceil(max_samples / block_size)`` blocks of each point are re-drawn
with the run's block seeds (:func:`stereo_uq.groundtruth.montecarlo.iter_blocks`): for the plain
estimator exactly the Monte Carlo run's samples, for the control-variate estimator
(whose blocks are antithetic pairs) independent draws from the same generators, so
that the samples are i.i.d. and the binomial standard error of coverage holds. They
are on the same declared estimand (the caller passes the conditioned ``func``;
:meth:`stereo_uq.geometry.models.Model.conditioned`).
"""

from __future__ import annotations

import numpy as np

from stereo_uq.core.cholesky import whiten_rows
from stereo_uq.core.perf import one_blas_thread
from stereo_uq.evaluation.metrics import chi2_threshold
from stereo_uq.geometry.estimand import to_inverse_depth
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth.density import REPRESENTATIONS, hellinger_from_sums, hellinger_terms, log_density
from stereo_uq.groundtruth.ensemble import RigEnsemble

__all__ = ["sample_diagnostics", "coverage_se"]


def coverage_se(coverage, n) -> np.ndarray:
    """Binomial standard error ``sqrt(c (1 - c) / n)`` of a coverage fraction from ``n`` samples.

    ``c (1 - c)`` is floored at ``1 / n`` so that a coverage of exactly 0 or 1 (no sample outside)
    still gets the standard error of one sample's worth, not 0.
    """
    c, n = np.asarray(coverage, dtype=float), np.asarray(n, dtype=float)
    return np.sqrt(np.maximum(c * (1 - c), 1.0 / n) / n)


@one_blas_thread
def sample_diagnostics(func, plan: mc.BlockPlan, gaussians: dict, level: float = 0.95,
                       quantiles=(0.025, 0.5, 0.975), exact=None, d_min_px: float | None = None,
                       levels=(), hellinger_blocks: int | None = None, triangulated: dict | None = None) -> dict:
    """Coverage, exact Hellinger distance, depth quantiles and inverse-depth block statistics.

    Parameters
    ----------
    func : callable, ``(B, 4) -> (B, 3)``
        The conditioned triangulation (non-finite rows are the rejected samples).
    plan : BlockPlan
        The blocks to draw (:func:`stereo_uq.groundtruth.montecarlo.iter_blocks`; the pipeline passes the
        run's first blocks, :meth:`stereo_uq.groundtruth.settings.MonteCarloSettings.first_blocks`), with the
        pixel means ``(N, 4)`` and covariances ``(N, 4, 4)``.
    gaussians : dict
        ``name -> (mu (N, 3), S (N, 3, 3), representation)`` with representation
        ``"cartesian"`` (X, Y, Z) or ``"inverse_depth"`` (X/Z, Y/Z, 1/Z).
    level : float
        Probability of the ellipsoid ``(y - mu)^T S^-1 (y - mu) <= chi2.ppf(level, 3)``.
    exact : RectifiedStereo or RigEnsemble, optional
        For a rectified rig: the exact density (:mod:`stereo_uq.groundtruth.density`) gives the
        Hellinger distance of every Gaussian; for an ensemble of rigs (calibration uncertainty,
        :class:`stereo_uq.groundtruth.ensemble.RigEnsemble`) its estimated mixture density does; ``d_min_px``
        is then required.
    levels : sequence of float
        More ellipsoid levels whose coverage is counted from the same samples (``coverage_at``).
    hellinger_blocks : int, optional
        Judge the Hellinger distance on each point's first ``hellinger_blocks`` blocks only (default: all);
        its ``n`` is ``n_hellinger``.
    triangulated : dict, optional
        ``(point_id, block) -> list of (3, s)`` finite ``func`` values of the block's samples, as
        :func:`stereo_uq.groundtruth.montecarlo.block_statistics` keeps them (``keep``): used instead of drawing
        and triangulating the block again (every block of ``plan`` must be there).

    Returns
    -------
    dict with
        ``n`` (N,) accepted samples used; ``n_drawn`` (N,); ``n_hellinger`` (N,) those of the Hellinger sums;
        ``coverage``: name -> (N,) fraction inside the ellipsoid;
        ``coverage_at``: name -> (N, len(levels)) the same for each of ``levels``;
        ``hellinger``, ``hellinger_se``: name -> (N,) (only with ``exact``);
        ``depth_quantiles_m``: (N, len(quantiles));
        ``inverse_depth``: :class:`~stereo_uq.groundtruth.montecarlo.BlockStats` of ``(X/Z, Y/Z, 1/Z)`` per block.
    """
    _check_inputs(plan, gaussians, exact, d_min_px)
    mu = plan.mean
    N, n = mu.shape
    acc = _Sums(gaussians, N, plan.blocks.size, level, levels, len(quantiles))
    buf = np.empty(n * plan.largest)
    for blk in plan:
        i = blk.i
        if blk.first_of_point:
            depths = []
        if triangulated is not None:
            parts = triangulated[(blk.point_id, blk.k)]
            yT = parts[0] if len(parts) == 1 else np.concatenate(parts, axis=1)
        else:
            yT = np.asarray(func(blk.samples(out=buf).T)).T
            yT = yT[:, np.isfinite(yT).all(axis=0)]  # (3, s) accepted samples
        iT = to_inverse_depth(yT, axis=0)
        acc.add_counts(i, blk.k, blk.size, iT)
        log_p = None
        if exact is not None and yT.shape[1] and (hellinger_blocks is None or blk.k < hellinger_blocks):
            log_p = {"cartesian": _exact_log_density(exact, mu[i], plan.cov[i], yT.T, d_min_px, plan.noise)}
            log_p["inverse_depth"] = log_p["cartesian"] + 4 * np.log(yT[2])  # |dy / d iota| = Z^4
            acc.out["n_hellinger"][i] += yT.shape[1]
        for name in acc.names:
            acc.add_gaussian(name, i, yT if gaussians[name][2] == "cartesian" else iT, log_p)
        depths.append(yT[2].copy())
        if blk.last_of_point:
            z = np.concatenate(depths)
            if z.size < 2:
                raise ValueError(f"point {blk.point_id}: fewer than 2 accepted samples for diagnostics")
            acc.out["depth_quantiles_m"][i] = np.quantile(z, quantiles)
    return acc.result(exact is not None)


def _exact_log_density(exact, mean, cov, points, d_min_px, noise) -> np.ndarray:
    """The exact log density of one rig, or the estimated one of an ensemble of rigs, at ``points (S, 3)``."""
    if isinstance(exact, RigEnsemble):
        return exact.log_density(mean, cov, points, d_min_px)
    return log_density(exact, mean, cov, points, d_min_px, "cartesian", noise)


def _check_inputs(plan, gaussians: dict, exact, d_min_px) -> None:
    """:func:`sample_diagnostics`'s checks, each naming the bad input."""
    for name, g in gaussians.items():
        if len(g) != 3 or g[2] not in REPRESENTATIONS:
            raise ValueError(f"gaussians[{name!r}] must be (mean, cov, representation in {REPRESENTATIONS})")
    if exact is not None and d_min_px is None:
        raise ValueError("the exact density needs the estimand's d_min_px")
    if exact is not None and not plan.noise.elliptical:
        raise ValueError(f"no exact density for {plan.noise.describe()} pixel noise")
    if plan.blocks.size and not np.array_equal(plan.blocks, np.arange(plan.blocks.size)):
        raise ValueError(f"the diagnostics use the run's first blocks 0..K-1, got blocks {plan.blocks.tolist()[:8]}")


class _Sums:
    """The running sums of :func:`sample_diagnostics` over the blocks of ``N`` points (``K`` blocks each)."""

    def __init__(self, gaussians: dict, N: int, K: int, level: float, levels, n_quantiles: int):
        self.gaussians, self.names, self.K = gaussians, list(gaussians), K
        self.thr = chi2_threshold(level, 3)
        self.thr_at = np.array([chi2_threshold(v, 3) for v in levels])
        self.chol = {k: np.linalg.cholesky(np.asarray(g[1], dtype=float)) for k, g in gaussians.items()}
        # log N(y; m, L L^T) = -|L^-1 (y - m)|^2 / 2 - sum log diag L - (3/2) log 2 pi: the solve serves coverage too
        self.log_norm = {k: -np.log(np.diagonal(c, axis1=-2, axis2=-1)).sum(axis=-1) - 1.5 * np.log(2 * np.pi)
                         for k, c in self.chol.items()}
        self.inside = {k: np.zeros(N, np.int64) for k in self.names}
        self.inside_at = {k: np.zeros((N, self.thr_at.size), np.int64) for k in self.names}
        self.sums = {k: np.zeros((N, 2)) for k in self.names}
        self.out = {"n": np.zeros(N, np.int64), "n_drawn": np.zeros(N, np.int64), "n_hellinger": np.zeros(N, np.int64),
                    "depth_quantiles_m": np.zeros((N, n_quantiles))}
        self.id_count, self.id_rej = np.zeros((N, K), np.int64), np.zeros((N, K), np.int64)
        self.id_mean, self.id_m2 = np.zeros((N, K, 3)), np.zeros((N, K, 3, 3))

    def add_counts(self, i: int, k: int, size: int, iT: np.ndarray) -> None:
        """One block of point ``i``: the sample counts and the inverse-depth block statistics."""
        c = iT.shape[1]
        self.out["n_drawn"][i] += size
        self.out["n"][i] += c
        self.id_count[i, k], self.id_rej[i, k] = c, size - c
        if c:
            self.id_mean[i, k] = iT.mean(axis=1)
            dev = iT - self.id_mean[i, k][:, None]
            self.id_m2[i, k] = dev @ dev.T

    def add_gaussian(self, name: str, i: int, pts: np.ndarray, log_p: dict | None) -> None:
        """One block's samples ``pts`` (3, s) in the Gaussian's representation: coverage and Hellinger sums."""
        gm, _, rep = self.gaussians[name]
        w = whiten_rows(self.chol[name][i], pts.T - np.asarray(gm[i], dtype=float)).T
        maha = np.einsum("ij,ij->j", w, w)
        self.inside[name][i] += int(np.count_nonzero(maha <= self.thr))
        if self.thr_at.size:
            self.inside_at[name][i] += np.count_nonzero(maha[None, :] <= self.thr_at[:, None], axis=1)
        if log_p is not None:
            e = hellinger_terms(self.log_norm[name][i] - 0.5 * maha, log_p[rep])
            self.sums[name][i] += (e.sum(), np.dot(e, e))

    def result(self, with_hellinger: bool) -> dict:
        out, names = self.out, self.names
        out["coverage"] = {k: self.inside[k] / out["n"] for k in names}
        out["coverage_at"] = {k: self.inside_at[k] / out["n"][:, None] for k in names}
        if with_hellinger:
            hs = {k: hellinger_from_sums(out["n_hellinger"], self.sums[k][:, 0], self.sums[k][:, 1]) for k in names}
            out["hellinger"] = {k: v[0] for k, v in hs.items()}
            out["hellinger_se"] = {k: v[1] for k, v in hs.items()}
        out["inverse_depth"] = mc.BlockStats(np.arange(self.K), self.id_count, self.id_rej, self.id_mean, self.id_m2)
        return out
