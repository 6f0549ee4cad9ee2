"""The metrics stage: what the samples say of each propagated Gaussian, and the ``metrics`` table.

Layer: pipeline. :func:`scene_metrics` (re-exported by :mod:`stereo_uq.pipeline.stages`) is two steps:
:func:`scene_diagnostics` draws the run's first samples again through the block loop and
computes coverage, the exact Hellinger distance, quantiles, inverse-depth moments and the
quadrature reference; :func:`metrics_table` assembles the columns.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from stereo_uq.evaluation.diagnostics import coverage_se, sample_diagnostics
from stereo_uq.evaluation.metrics import CARTESIAN_ONLY, metrics_where_defined
from stereo_uq.geometry.noise import GAUSSIAN
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth.ensemble import RigEnsemble
from stereo_uq.groundtruth.reference import rectified_moments
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.groundtruth.settings import MonteCarloSettings
from stereo_uq.pipeline import frames, schemas
from stereo_uq.pipeline.scenes import rig_groups, scene_inputs
from stereo_uq.propagation.calibrated import CalibrationSigmas, calibrated

__all__ = ["scene_metrics", "scene_diagnostics", "metrics_table", "Gaussians", "SceneDiagnostics", "MC_KEY"]


def _diagnostics_moments(stats: mc.BlockStats, groups: int) -> mc.MonteCarloMoments:
    """Moments (with jackknife groups) of the diagnostics' per-block statistics (inverse depth)."""
    return mc.finalise(stats, min(groups, stats.blocks.size))


@dataclass
class Gaussians:
    """The propagated Gaussians of one scene: per ``(method, variant)`` key, the mean ``(N, 3)``,
    covariance ``(N, 3, 3)``, validity ``(N,)`` and representation (``cartesian`` / ``inverse_depth``)."""

    mean: dict
    cov: dict
    valid: dict
    representation: dict

    @classmethod
    def from_tables(cls, propagated: list[pd.DataFrame]) -> Gaussians:
        prop = pd.concat(propagated, ignore_index=True).sort_values(["method", "variant", "point_id"], kind="stable")
        g = cls({}, {}, {}, {})
        for k in dict.fromkeys(zip(prop["method"], prop["variant"])):
            p = prop[(prop["method"] == k[0]) & (prop["variant"] == k[1])]
            g.valid[k], g.representation[k] = p["valid"].to_numpy(), p["representation"].iloc[0]
            g.mean[k], g.cov[k] = p[schemas.vec_columns("mean")].to_numpy(dtype=float), schemas.cov_from_columns(p, "cov")
        return g

    @property
    def keys(self) -> list:
        return list(self.mean)

    def for_diagnostics(self, rows=slice(None)) -> dict:
        """``key -> (mean, cov, representation)`` of these rows for
        :func:`stereo_uq.evaluation.diagnostics.sample_diagnostics`;
        where a method is undefined, a placeholder unit Gaussian (its values are discarded afterwards)."""
        out = {}
        for k in self.keys:
            gm, gc = self.mean[k][rows].copy(), self.cov[k][rows].copy()
            bad = ~self.valid[k][rows]
            gm[bad], gc[bad] = 0.0, np.eye(3)
            out[k] = (gm, gc, self.representation[k])
        return out


#: The key of the Gaussian of the Monte Carlo moments among the diagnostics' Gaussians.
MC_KEY = ("__mc__", "")


@dataclass
class SceneDiagnostics:
    """Per point of a scene, what the samples say of each Gaussian (:func:`scene_diagnostics`)."""

    coverage: dict
    hellinger: dict
    hellinger_se: dict
    n_coverage: np.ndarray
    depth_quantiles_m: np.ndarray
    inverse_depth: mc.MonteCarloMoments
    ref_mean_z_m: np.ndarray
    ref_std_z_m: np.ndarray
    ref_rejected_fraction: np.ndarray


def _exact_density(geometry, noise, calibration) -> bool:
    """Whether the Hellinger distance is judged: the exact density of a rectified rig
    (:mod:`stereo_uq.groundtruth.density`) under an elliptical noise model, or, with calibration uncertainty
    (Gaussian pixel noise), the ensemble's estimated mixture density (:mod:`stereo_uq.groundtruth.ensemble`)."""
    return geometry == "rectified" and noise.elliptical


def _density_of(model, settings: MonteCarloSettings):
    """What :func:`~stereo_uq.evaluation.diagnostics.sample_diagnostics` judges the Hellinger distance by, and on
    how many blocks: the rig itself (all blocks), an ensemble of rigs (its first blocks, the estimate being dearer),
    or None."""
    if not _exact_density(model.geometry, settings.noise, settings.calibration):
        return None, None
    if not settings.calibration.any:
        return model.rectified, None
    return RigEnsemble(model.rectified, settings.calibration), -(-settings.ensemble_hellinger_samples // settings.block_size)


def scene_diagnostics(scene: pd.DataFrame, res: mc.MonteCarloMoments, gauss: Gaussians,
                      settings: MonteCarloSettings, coverage_samples: int, level: float,
                      reference: bool = True, triangulated: dict | None = None) -> SceneDiagnostics:
    """Coverage, exact Hellinger distance (rectified rigs), depth quantiles, inverse-depth moments and
    the quadrature reference, rig group by rig group, from the run's first ``coverage_samples`` samples
    (:func:`stereo_uq.evaluation.diagnostics.sample_diagnostics`). An undefined method gets a placeholder unit
    Gaussian there; its values are discarded by :func:`metrics_table`. ``triangulated``: those samples' images,
    kept when the same job drew them for the moments (:func:`stereo_uq.pipeline.plan.fused_diagnostics`)."""
    name = scene["scenario"].iloc[0]
    pids, mu, cov = scene_inputs(scene)
    N, keys = len(scene), gauss.keys
    nan = lambda: np.full(N, np.nan)  # noqa: E731
    out = SceneDiagnostics({k: nan() for k in keys}, {k: nan() for k in keys + [MC_KEY]},
                           {k: nan() for k in keys + [MC_KEY]}, np.empty(N, np.int64), np.empty((N, 3)), None,
                           nan(), nan(), nan())
    id_stats = [None] * N
    blocks = settings.first_blocks(coverage_samples)
    key = scenario_seed(settings.seed, name)
    for rows, model in rig_groups(scene):
        g_rows = gauss.for_diagnostics(rows)
        g_rows[MC_KEY] = (res.mean[rows], res.cov[rows], "cartesian")
        # the exact density exists for a rectified rig and an elliptical noise model; for an ensemble of rigs it
        # is a mixture over them, estimated at the samples; the quadrature reference is the single rig's
        exact, h_blocks = _density_of(model, settings)
        model, mu_r, cov_r = calibrated(model, mu[rows], cov[rows], settings.calibration)
        plan = settings.plan(mu_r, cov_r, key, pids[rows], blocks)
        d = sample_diagnostics(model.conditioned(settings.d_min_px), plan, g_rows, level=level, exact=exact,
                               d_min_px=settings.d_min_px, hellinger_blocks=h_blocks, triangulated=triangulated)
        for k in keys:
            out.coverage[k][rows] = d["coverage"][k]
        if exact is not None:
            for k in keys + [MC_KEY]:
                out.hellinger[k][rows], out.hellinger_se[k][rows] = d["hellinger"][k], d["hellinger_se"][k]
            if reference and settings.noise.is_gaussian and not settings.calibration.any:
                rm, rc, kept = rectified_moments(exact, mu[rows], cov[rows], d_min=settings.d_min_px)
                out.ref_mean_z_m[rows], out.ref_std_z_m[rows] = rm[:, 2], np.sqrt(rc[:, 2, 2])
                out.ref_rejected_fraction[rows] = 1 - kept
        out.n_coverage[rows], out.depth_quantiles_m[rows] = d["n"], d["depth_quantiles_m"]
        id_res = _diagnostics_moments(d["inverse_depth"], res.loo_mean.shape[1])
        for j, r in enumerate(rows):
            id_stats[r] = (id_res, j)
    out.inverse_depth = _stack_moments([s_[0] for s_ in id_stats], [s_[1] for s_ in id_stats])
    return out


def metrics_table(scene: pd.DataFrame, res: mc.MonteCarloMoments, unstable: np.ndarray, gauss: Gaussians,
                  diag: SceneDiagnostics, level: float, d_min_px: float, reference: bool = True,
                  noise=None, calibration=None) -> pd.DataFrame:
    """The ``metrics`` table: one row per point x ``(method, variant)``, from the Monte Carlo moments
    ``res``, the Gaussians and the diagnostics (column meanings: :func:`scene_metrics`)."""
    name = scene["scenario"].iloc[0]
    N = len(scene)
    noise = GAUSSIAN if noise is None else noise
    calibration = CalibrationSigmas.from_mapping(calibration)
    exact = np.array([_exact_density(g, noise, calibration) for g in scene["geometry"]], dtype=bool)
    base = scene[["point_id", "sweep", "sweep_value", "geometry", "x_true_m", "z_true_m", "d_over_sigma_d",
                  "sigma_px", "baseline_m", "focal_px"]].reset_index(drop=True)
    # columns that do not depend on the method
    mc_cols = {
        "hellinger_available": exact,
        "hellinger_exact_mc_gaussian": diag.hellinger[MC_KEY],
        "hellinger_exact_mc_gaussian_se": diag.hellinger_se[MC_KEY],
    }
    tail = {
        "coverage_level": level,
        "coverage_samples": diag.n_coverage,
        "estimand_d_min_px": d_min_px,
        "mc_mean_z_m": res.mean[:, 2],
        "mc_mean_z_se_m": res.mean_se[:, 2],
        "mc_std_z_m": np.sqrt(res.cov[:, 2, 2]),
        "mc_std_z_se_m": res.std_se[:, 2],
    }
    after = {
        "rejected_fraction": res.rejected_fraction,
        "moments_unstable": unstable,
        "depth_q025_m": diag.depth_quantiles_m[:, 0],
        "depth_median_m": diag.depth_quantiles_m[:, 1],
        "depth_q975_m": diag.depth_quantiles_m[:, 2],
        "ref_available": exact & reference & noise.is_gaussian & (not calibration.any),
        "ref_mean_z_m": diag.ref_mean_z_m,
        "ref_std_z_m": diag.ref_std_z_m,
        "ref_rejected_fraction": diag.ref_rejected_fraction,
        "mc_minus_ref_z_in_se": (res.mean[:, 2] - diag.ref_mean_z_m) / res.mean_se[:, 2],
        "mc_minus_ref_std_z_in_se": (np.sqrt(res.cov[:, 2, 2]) - diag.ref_std_z_m) / res.std_se[:, 2],
        "inv_depth_mean_per_m": diag.inverse_depth.mean[:, 2],
        "inv_depth_std_per_m": np.sqrt(diag.inverse_depth.cov[:, 2, 2]),
    }
    tables = []
    for k in gauss.keys:
        v, rep = gauss.valid[k], gauss.representation[k]
        m, C = gauss.mean[k], gauss.cov[k]
        met = metrics_where_defined(m, C, diag.inverse_depth if rep == "inverse_depth" else res, v)
        if rep == "inverse_depth":
            met.update({col: np.full(N, np.nan) for col in CARTESIAN_ONLY})
        cart = v & (rep == "cartesian")
        where_valid = lambda a: np.where(v, a, np.nan)  # noqa: E731
        cols = {"method": k[0], "variant": k[1], "representation": rep, **met,
                "coverage": where_valid(diag.coverage[k]),
                "coverage_se": where_valid(coverage_se(diag.coverage[k], diag.n_coverage)),
                "hellinger_exact": where_valid(diag.hellinger[k]),
                "hellinger_exact_se": where_valid(diag.hellinger_se[k]),
                **mc_cols, "method_valid": v, **tail,
                "method_mean_z_m": np.where(cart, m[:, 2], np.nan),
                "method_std_z_m": np.where(cart, np.sqrt(C[:, 2, 2]), np.nan),
                **after}
        df = base.copy()
        df.insert(0, "scenario", name)
        tables.append(df.assign(**cols))
    return pd.concat(tables, ignore_index=True)


def scene_metrics(scene: pd.DataFrame, mc_df: pd.DataFrame, groups_df: pd.DataFrame,
                  propagated: list[pd.DataFrame], settings: MonteCarloSettings, coverage_samples: int,
                  level: float, reference: bool = True, triangulated: dict | None = None) -> pd.DataFrame:
    """Every metric per point x method (and variant) with its MC uncertainty, on the declared estimand.

    Rows where the method is undefined (``valid = False`` in its propagated
    table) have ``method_valid = False`` and NaN metrics.
    Moment metrics carry jackknife standard errors (``*_se``); coverage is the
    fraction of the run's first ``coverage_samples`` samples (re-drawn with the
    same seeds, conditioned on ``d > d_min_px``) inside the method's ``level``
    ellipsoid, with its binomial s.e. For rectified rigs ``hellinger_exact`` is the
    Hellinger distance between the exact distribution (:mod:`stereo_uq.groundtruth.density`)
    and the method's Gaussian, estimated from the same samples (with calibration uncertainty the exact
    distribution is the mixture over rigs, :mod:`stereo_uq.groundtruth.ensemble`, judged on the first
    ``settings.ensemble_hellinger_samples`` samples); elsewhere it is
    NaN with ``hellinger_available = False``. ``hellinger_exact_mc_gaussian`` is
    the same distance for the Gaussian of the MC moments: the floor no Cartesian
    Gaussian can go below. ``reference = False`` skips the quadrature reference moments
    (``ref_available = False``, NaN ``ref_*`` columns).
    Rows with ``representation = "inverse_depth"`` compare the method's Gaussian
    in ``(X/Z, Y/Z, 1/Z)`` with the MC samples mapped there (moments from the
    diagnostics' samples); metrics in Cartesian units (:data:`~stereo_uq.evaluation.metrics.CARTESIAN_ONLY`)
    do not apply to them and are NaN.

    Two steps: :func:`scene_diagnostics` (everything drawn from samples) and :func:`metrics_table`
    (the columns).
    """
    name = scene["scenario"].iloc[0]
    res = frames.mc_from_tables(mc_df, groups_df)
    if not np.array_equal(np.sort(mc_df["point_id"].to_numpy()), scene_inputs(scene)[0]):
        raise ValueError(f"scenario {name}: Monte Carlo table does not match the scene's points")
    gauss = Gaussians.from_tables(propagated)
    diag = scene_diagnostics(scene, res, gauss, settings, coverage_samples, level, reference, triangulated)
    unstable = mc_df.sort_values("point_id")["moments_unstable"].to_numpy()
    return metrics_table(scene, res, unstable, gauss, diag, level, settings.d_min_px, reference, settings.noise,
                         settings.calibration)


def _stack_moments(parts: list, index: list) -> mc.MonteCarloMoments:
    """One :class:`~stereo_uq.groundtruth.montecarlo.MonteCarloMoments` from rows ``index[i]`` of ``parts[i]``."""
    pick = lambda name: np.stack([getattr(p, name)[j] for p, j in zip(parts, index)])  # noqa: E731
    if len({p.loo_mean.shape[1] for p in parts}) != 1:
        raise ValueError("rig groups of one scene have different numbers of diagnostics blocks")
    return mc.MonteCarloMoments(pick("mean"), pick("cov"), pick("mean_se"), pick("cov_se"), pick("n_used"),
                                pick("n_rejected"), pick("loo_mean"), pick("loo_cov"), pick("std_se"))
