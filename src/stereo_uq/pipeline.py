"""The pipeline's stages as plain functions on DataFrames (no Snakemake imports).

Each rule script in ``scripts/`` reads its inputs, calls one function here,
and writes the result with :mod:`stereo_uq.io`. Rows of a scene may belong to
different rigs (a baseline sweep); stages group rows by rig so that every
group is processed vectorised.
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

from . import io
from . import montecarlo as mc
from .diagnostics import coverage_se, sample_diagnostics
from .estimand import check_d_min
from .metrics import CARTESIAN_ONLY, metrics_where_defined
from .methods import METHODS, method_call, propagate_points
from .propagate import unscented
from .reference import rectified_moments
from .scenes import rig_groups, scenario_seed, scene_inputs
from . import variance_reduction as vr

__all__ = [
    "mc_shard", "mc_merge", "propagate_scene", "scene_metrics", "ut_parameter_study",
    "METHODS", "effective_estimator", "shard_table",
]


log = logging.getLogger("stereo_uq")



def shard_table(estimator: str) -> str:
    """The table name of a Monte Carlo shard: ``mc_shard`` (plain) or ``mc_shard_cv`` (control variate)."""
    return {"plain": "mc_shard", "control_variate": "mc_shard_cv"}[estimator]


def effective_estimator(estimator: str, geometry: str) -> str:
    """The estimator a scenario runs with: ``control_variate`` needs the closed-form ``P(d > d_min)`` of a
    rectified rig (:mod:`stereo_uq.variance_reduction`); other geometries use ``plain``."""
    if estimator not in vr.ESTIMATORS:
        raise ValueError(f"montecarlo.estimator must be one of {vr.ESTIMATORS}, got {estimator!r}")
    return estimator if geometry == "rectified" else "plain"


def _taylor_inputs(scene: pd.DataFrame, d_min_px: float):
    """Per point of a rectified scene: ``E[q~]``, ``E[q~ q~^T]``, the centre ``f(mu)`` and ``P(d > d_min)``."""
    from .estimand import kept_probability
    from .propagate import second_order

    pids, mu, cov = scene_inputs(scene)
    N = len(scene)
    eq, eqq, c, p = np.empty((N, 3)), np.empty((N, 3, 3)), np.empty((N, 3)), np.empty(N)
    for rows, model in rig_groups(scene):
        st = model.rectified
        mq, cq = second_order(st.triangulate, mu[rows], cov[rows], st.jacobian, st.hessian)
        c[rows] = st.triangulate(mu[rows])
        eq[rows], eqq[rows] = vr.taylor_moments(mq, cq, c[rows])
        p[rows] = kept_probability(st.disparity(mu[rows]), st.sigma_disparity(cov[rows]), d_min_px)
    return eq, eqq, c, p


def mc_shard(scene: pd.DataFrame, seed: int, samples: int, block_size: int, shards: int, shard: int,
             d_min_px: float, estimator: str = "plain") -> pd.DataFrame:
    """Per point, the mergeable statistics of the blocks of one shard, on the declared estimand
    ``d > d_min_px`` (samples outside it are rejected and counted).

    ``estimator = "plain"`` gives table ``mc_shard``; ``"control_variate"`` (rectified scenes) draws
    antithetic blocks and gives table ``mc_shard_cv``: the plain statistics of those samples plus
    the control-variate terms (:mod:`stereo_uq.variance_reduction`).
    """
    d_min_px = check_d_min(d_min_px)
    geometries = set(scene["geometry"])
    if estimator == "control_variate" and geometries != {"rectified"}:
        raise ValueError(f"the control-variate estimator needs a rectified scene, got geometry {sorted(geometries)}")
    name = scene["scenario"].iloc[0]
    blocks = mc.shard_blocks(samples, block_size, shards, shard)
    pids, mu, cov = scene_inputs(scene)
    parts = []
    t0 = time.perf_counter()
    total = len(scene) * int(mc.block_sizes(samples, block_size)[blocks].sum())
    done = [0]

    def progress(points_done, samples_done):
        log.info("scenario %s shard %d: %d/%d points, %d/%d samples, %.1f s",
                 name, shard, done[0] + points_done, len(scene), samples_done, total, time.perf_counter() - t0)

    for rows, model in rig_groups(scene):
        key = scenario_seed(seed, name)
        if estimator == "control_variate":
            st, cv = vr.cv_block_statistics(model.conditioned(d_min_px), model.jacobian(mu[rows]),
                                            model.hessian(mu[rows]), mu[rows], cov[rows], samples, key, block_size,
                                            blocks=blocks, point_ids=pids[rows], progress=progress)
            frame = io.block_stats_frame(pids[rows], "block", blocks, st).merge(io.cv_stats_frame(pids[rows], cv),
                                                                         on=["point_id", "block"], validate="1:1")
        else:
            st = mc.block_statistics(model.conditioned(d_min_px), mu[rows], cov[rows], samples, key, block_size,
                                     blocks=blocks, point_ids=pids[rows], progress=progress)
            frame = io.block_stats_frame(pids[rows], "block", blocks, st)
        done[0] += rows.size
        parts.append(frame)
    return pd.concat(parts, ignore_index=True).sort_values(["point_id", "block"], kind="stable").reset_index(drop=True)


def mc_merge(shards: list[pd.DataFrame], samples: int, block_size: int, groups: int,
             unstable_rel_se: float, estimator: str = "plain", scene: pd.DataFrame | None = None,
             d_min_px: float | None = None) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Merge shard tables exactly, in block order; return the ``montecarlo`` and ``mc_groups`` tables.

    With ``estimator = "control_variate"`` (shards of table ``mc_shard_cv``; ``scene`` and
    ``d_min_px`` give the Taylor moments and ``P(d > d_min)``) each point keeps the
    control-variate moments unless they are less precise than the plain moments of the same
    samples (:func:`stereo_uq.variance_reduction.choose`); ``estimator`` and the
    variance-reduction factors are columns of the result.
    A point is flagged ``moments_unstable`` when the jackknife relative standard
    error of its depth variance exceeds ``unstable_rel_se``.
    """
    table = pd.concat(shards, ignore_index=True)
    pids, stats = io.block_stats_from_frame(table, "block")
    K = mc.block_sizes(samples, block_size).size
    if not np.array_equal(stats.blocks, np.arange(K)):
        missing = sorted(set(range(K)) - set(stats.blocks.tolist()))
        raise ValueError(f"shards do not cover every block exactly once (missing blocks {missing[:10]})")
    if estimator == "control_variate":
        if scene is None or d_min_px is None:
            raise ValueError("the control-variate merge needs the scene and d_min_px")
        scene = scene.sort_values("point_id")
        if not np.array_equal(scene["point_id"].to_numpy(), pids):
            raise ValueError("the scene's points do not match the shards'")
        res_cv, res_plain = vr.finalise_cv(stats, io.cv_stats_from_frame(table), *_taylor_inputs(scene, d_min_px), groups)
        res, used, f_var, f_mean = vr.choose(res_cv, res_plain)
    else:
        res = mc.finalise(stats, groups)
        used, f_var, f_mean = np.full(len(pids), "plain", dtype=object), np.ones(len(pids)), np.ones(len(pids))
    out = pd.DataFrame({"point_id": pids, "n_used": res.n_used, "n_rejected": res.n_rejected,
                        "rejected_fraction": res.rejected_fraction})
    for a, c in enumerate(io.vec_columns("mean")):
        out[c] = res.mean[:, a]
    out = out.assign(**io.cov_to_columns(res.cov, "cov"))
    for a, c in enumerate(io.vec_columns("mean_se")):
        out[c] = res.mean_se[:, a]
    out = out.assign(**io.cov_to_columns(res.cov_se, "cov_se"))
    for a, c in enumerate(io.vec_columns("std_se")):
        out[c] = res.std_se[:, a]
    out["var_z_rel_se"] = res.var_z_rel_se
    out["moments_unstable"] = res.depth_variance_unstable(unstable_rel_se)
    out["estimator"] = used.astype(str)
    out["variance_reduction_var_z"] = f_var
    out["variance_reduction_mean_z"] = f_mean
    return out, io.loo_frame(pids, res)


def propagate_scene(scene: pd.DataFrame, method: str, params: dict, variant: str = "default") -> pd.DataFrame:
    """Propagate every point of a scene with one method (table ``propagated``).

    ``seconds_per_point`` is the wall-clock time of the vectorised call on the valid
    points of the point's rig group divided by their number (best of 3 repeats).
    Where the method is undefined at a point (it raises ``ValueError``, e.g. a sigma
    point or quadrature node with d <= 0) the row has ``valid = False``, the reason
    in ``failure``, and NaN moments and time; the other points are unaffected.
    ``representation`` says what the mean and covariance columns hold:
    ``cartesian`` (X, Y, Z in metres) or ``inverse_depth`` (X/Z, Y/Z and 1/Z in
    1, 1 and 1/m, despite the columns' metre units).
    """
    if method not in METHODS:
        raise ValueError(f"unknown method {method!r}; known: {sorted(METHODS)}")
    pids, mu, cov = scene_inputs(scene)
    N = len(scene)
    mean_y, cov_y = np.full((N, 3), np.nan), np.full((N, 3, 3), np.nan)
    secs, failure = np.full(N, np.nan), np.full(N, "", dtype=object)
    rep = "cartesian"
    for rows, model in rig_groups(scene):
        fn, func, kw, rep = method_call(model, method, params)
        mean_y[rows], cov_y[rows], secs[rows], failure[rows] = propagate_points(fn, func, mu[rows], cov[rows], kw,
                                                                                 pids[rows], method)
    out = pd.DataFrame({"point_id": pids, "method": method, "variant": variant, "representation": rep})
    for a, c in enumerate(io.vec_columns("mean")):
        out[c] = mean_y[:, a]
    out = out.assign(**io.cov_to_columns(cov_y, "cov"))
    out["seconds_per_point"] = secs
    out["valid"] = failure == ""
    out["failure"] = failure.astype(str)
    return out


def _diagnostics_moments(stats: mc.BlockStats, groups: int) -> mc.MonteCarloMoments:
    """Moments (with jackknife groups) of the diagnostics' per-block statistics (inverse depth)."""
    return mc.finalise(stats, min(groups, stats.blocks.size))


def scene_metrics(scene: pd.DataFrame, mc_df: pd.DataFrame, groups_df: pd.DataFrame,
                  propagated: list[pd.DataFrame], seed: int, samples: int, block_size: int,
                  coverage_samples: int, level: float, d_min_px: float, reference: bool = True) -> pd.DataFrame:
    """Every metric per point x method (and variant) with its MC uncertainty, on the declared estimand.

    Rows where the method is undefined (``valid = False`` in its propagated
    table) have ``method_valid = False`` and NaN metrics.
    Moment metrics carry jackknife standard errors (``*_se``); coverage is the
    fraction of the run's first ``coverage_samples`` samples (re-drawn with the
    same seeds, conditioned on ``d > d_min_px``) inside the method's ``level``
    ellipsoid, with its binomial s.e. For rectified rigs ``hellinger_exact`` is the
    Hellinger distance between the exact distribution (:mod:`stereo_uq.density`)
    and the method's Gaussian, estimated from the same samples; elsewhere it is
    NaN with ``hellinger_available = False``. ``hellinger_exact_mc_gaussian`` is
    the same distance for the Gaussian of the MC moments: the floor no Cartesian
    Gaussian can go below. ``reference = False`` skips the quadrature reference moments
    (``ref_available = False``, NaN ``ref_*`` columns).
    Rows with ``representation = "inverse_depth"`` compare the method's Gaussian
    in ``(X/Z, Y/Z, 1/Z)`` with the MC samples mapped there (moments from the
    diagnostics' samples); metrics in Cartesian units (:data:`~stereo_uq.metrics.CARTESIAN_ONLY`)
    do not apply to them and are NaN.
    """
    d_min_px = check_d_min(d_min_px)
    name = scene["scenario"].iloc[0]
    res = io.mc_from_tables(mc_df, groups_df)
    pids, mu, cov = scene_inputs(scene)
    if not np.array_equal(np.sort(mc_df["point_id"].to_numpy()), pids):
        raise ValueError(f"scenario {name}: Monte Carlo table does not match the scene's points")
    prop = pd.concat(propagated, ignore_index=True).sort_values(["method", "variant", "point_id"], kind="stable")
    keys = list(dict.fromkeys(zip(prop["method"], prop["variant"])))
    N = len(scene)
    gauss, valid, rep = {}, {}, {}
    for k in keys:
        p = prop[(prop["method"] == k[0]) & (prop["variant"] == k[1])]
        valid[k], rep[k] = p["valid"].to_numpy(), p["representation"].iloc[0]
        gauss[k] = (p[io.vec_columns("mean")].to_numpy(dtype=float), io.cov_from_columns(p, "cov"))
    # sample diagnostics (coverage, exact Hellinger, inverse-depth moments), rig group by rig group;
    # an undefined method gets a placeholder unit Gaussian there (its row's diagnostics are discarded below)
    mc_key = ("__mc__", "")
    coverage = {k: np.full(N, np.nan) for k in keys}
    hell = {k: np.full(N, np.nan) for k in keys + [mc_key]}
    hell_se = {k: np.full(N, np.nan) for k in keys + [mc_key]}
    n_cov, quant = np.empty(N, np.int64), np.empty((N, 3))
    id_stats = [None] * N
    ref_mean, ref_std, ref_rej = np.full(N, np.nan), np.full(N, np.nan), np.full(N, np.nan)
    rectified = (scene["geometry"] == "rectified").to_numpy()
    for rows, model in rig_groups(scene):
        g_rows = {}
        for k in keys:
            gm, gc = gauss[k][0][rows].copy(), gauss[k][1][rows].copy()
            bad = ~valid[k][rows]
            gm[bad], gc[bad] = 0.0, np.eye(3)
            g_rows[k] = (gm, gc, rep[k])
        g_rows[mc_key] = (res.mean[rows], res.cov[rows], "cartesian")
        exact = model.rectified if model.geometry == "rectified" else None
        d = sample_diagnostics(model.conditioned(d_min_px), mu[rows], cov[rows], samples, scenario_seed(seed, name),
                               block_size, coverage_samples, g_rows, level=level, point_ids=pids[rows],
                               exact=exact, d_min_px=d_min_px)
        for k in keys:
            coverage[k][rows] = d["coverage"][k]
        if exact is not None:
            for k in keys + [mc_key]:
                hell[k][rows], hell_se[k][rows] = d["hellinger"][k], d["hellinger_se"][k]
            if reference:
                rm, rc, kept = rectified_moments(exact, mu[rows], cov[rows], d_min=d_min_px)
                ref_mean[rows], ref_std[rows], ref_rej[rows] = rm[:, 2], np.sqrt(rc[:, 2, 2]), 1 - kept
        n_cov[rows], quant[rows] = d["n"], d["depth_quantiles_m"]
        id_res = _diagnostics_moments(d["inverse_depth"], res.loo_mean.shape[1])
        for j, r in enumerate(rows):
            id_stats[r] = (id_res, j)
    res_id = _stack_moments([s_[0] for s_ in id_stats], [s_[1] for s_ in id_stats])
    unstable = mc_df.sort_values("point_id")["moments_unstable"].to_numpy()
    base = scene[["point_id", "sweep", "sweep_value", "geometry", "x_true_m", "z_true_m", "d_over_sigma_d",
                  "sigma_px", "baseline_m", "focal_px"]].reset_index(drop=True)
    frames = []
    for k in keys:
        v = valid[k]
        m, C = gauss[k]
        truth = res_id if rep[k] == "inverse_depth" else res
        met = metrics_where_defined(m, C, truth, v)
        cart = v & (rep[k] == "cartesian")
        if rep[k] == "inverse_depth":
            for col in CARTESIAN_ONLY:
                met[col] = np.full(N, np.nan)
        df = base.copy()
        df.insert(0, "scenario", name)
        df["method"], df["variant"] = k
        df["representation"] = rep[k]
        for col, val in met.items():
            df[col] = val
        df["coverage"] = np.where(v, coverage[k], np.nan)
        df["coverage_se"] = np.where(v, coverage_se(coverage[k], n_cov), np.nan)
        df["hellinger_exact"] = np.where(v, hell[k], np.nan)
        df["hellinger_exact_se"] = np.where(v, hell_se[k], np.nan)
        df["hellinger_available"] = rectified
        df["hellinger_exact_mc_gaussian"] = hell[mc_key]
        df["hellinger_exact_mc_gaussian_se"] = hell_se[mc_key]
        df["method_valid"] = v
        df["coverage_level"] = level
        df["coverage_samples"] = n_cov
        df["estimand_d_min_px"] = d_min_px
        df["mc_mean_z_m"] = res.mean[:, 2]
        df["mc_mean_z_se_m"] = res.mean_se[:, 2]
        df["mc_std_z_m"] = np.sqrt(res.cov[:, 2, 2])
        df["mc_std_z_se_m"] = res.std_se[:, 2]
        df["method_mean_z_m"] = np.where(cart, m[:, 2], np.nan)
        df["method_std_z_m"] = np.where(cart, np.sqrt(C[:, 2, 2]), np.nan)
        df["rejected_fraction"] = res.rejected_fraction
        df["moments_unstable"] = unstable
        df["depth_q025_m"], df["depth_median_m"], df["depth_q975_m"] = quant.T
        df["ref_available"] = rectified & reference
        df["ref_mean_z_m"], df["ref_std_z_m"], df["ref_rejected_fraction"] = ref_mean, ref_std, ref_rej
        df["mc_minus_ref_z_in_se"] = (res.mean[:, 2] - ref_mean) / res.mean_se[:, 2]
        df["mc_minus_ref_std_z_in_se"] = (df["mc_std_z_m"] - ref_std) / res.std_se[:, 2]
        df["inv_depth_mean_per_m"] = res_id.mean[:, 2]
        df["inv_depth_std_per_m"] = np.sqrt(res_id.cov[:, 2, 2])
        frames.append(df)
    return pd.concat(frames, ignore_index=True)


def _stack_moments(parts: list, index: list) -> mc.MonteCarloMoments:
    """One :class:`~stereo_uq.montecarlo.MonteCarloMoments` from rows ``index[i]`` of ``parts[i]``."""
    pick = lambda name: np.stack([getattr(p, name)[j] for p, j in zip(parts, index)])  # noqa: E731
    if len({p.loo_mean.shape[1] for p in parts}) != 1:
        raise ValueError("rig groups of one scene have different numbers of diagnostics blocks")
    return mc.MonteCarloMoments(pick("mean"), pick("cov"), pick("mean_se"), pick("cov_se"), pick("n_used"),
                                pick("n_rejected"), pick("loo_mean"), pick("loo_cov"), pick("std_se"))


def ut_parameter_study(scene: pd.DataFrame, mc_df: pd.DataFrame, groups_df: pd.DataFrame, alphas, betas,
                       kappas) -> pd.DataFrame:
    """The UT on every point for every (alpha, beta, kappa) of the grid, with moment metrics vs MC.

    The schema keeps kappa > -4, so ``n + lambda > 0`` for every combination.
    Rows: point x combination, with every moment metric of
    :func:`~stereo_uq.metrics.metrics_with_uncertainty`; where the UT is
    undefined (a sigma point with d <= 0, e.g. large alpha far away) the row has
    ``method_valid = False`` and NaN metrics.
    """
    res = io.mc_from_tables(mc_df, groups_df)
    pids, mu, cov = scene_inputs(scene)
    unstable = mc_df.sort_values("point_id")["moments_unstable"].to_numpy()
    N = len(scene)
    frames = []
    for a in alphas:
        for b in betas:
            for k in kappas:
                m, C = np.full((N, 3), np.nan), np.full((N, 3, 3), np.nan)
                failure = np.full(N, "", dtype=object)
                for rows, model in rig_groups(scene):
                    m[rows], C[rows], _, failure[rows] = propagate_points(
                        unscented, model.triangulate, mu[rows], cov[rows], dict(alpha=a, beta=b, kappa=k), pids[rows],
                        f"UT(alpha={a:g}, beta={b:g}, kappa={k:g})")
                ok = failure == ""
                met = metrics_where_defined(m, C, res, ok)
                df = scene[["point_id", "z_true_m", "d_over_sigma_d"]].reset_index(drop=True).copy()
                df["alpha"], df["beta"], df["kappa"] = float(a), float(b), float(k)
                df["moments_unstable"] = unstable
                df["method_valid"] = ok
                for col, v in met.items():
                    df[col] = v
                frames.append(df)
    return pd.concat(frames, ignore_index=True)
