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
from .metrics import metrics_with_uncertainty
from .propagate import PROPAGATORS, unscented
from .reference import rectified_moments
from .scenes import model_of, pixel_covariance, scenario_key

__all__ = [
    "setup_logging", "shard_blocks", "scene_inputs", "rig_groups", "mc_shard", "mc_merge",
    "mc_from_tables", "propagate_points", "propagate_scene", "scene_metrics", "ut_parameter_study", "REFERENCE_D_MIN_PX", "RIG_COLUMNS",
]

#: Disparity truncation of the semi-analytic reference moments (pixels); the MC rejects d <= 0.
REFERENCE_D_MIN_PX = 1e-3

log = logging.getLogger("stereo_uq")

RIG_COLUMNS = ["geometry", "focal_px", "baseline_m", "cx_px", "cy_px", "vergence_deg", "k1", "k2", "p1", "p2", "k3"]
_STAT_COLS = io.vec_columns("mean") + [f"m2_{io.AXES[i]}{io.AXES[j]}_m2" for i, j in io.COV_PAIRS]


def setup_logging(path=None, level=logging.INFO) -> logging.Logger:
    """Log to ``path`` (the rule's log file) and stderr, with timestamps; tune the allocator
    (:func:`stereo_uq.perf.tune_allocator`) for the job."""
    handlers = [logging.StreamHandler()]
    if path:
        handlers.append(logging.FileHandler(path, mode="w"))
    logging.basicConfig(level=level, format="%(asctime)s %(levelname)s %(message)s", handlers=handlers, force=True)
    import os
    import platform

    from .perf import tune_allocator

    log.info("host %s, SLURM job %s, allocator tuned: %s", platform.node(), os.environ.get("SLURM_JOB_ID", "none"),
             tune_allocator())
    return log


def shard_blocks(n_samples: int, block_size: int, shards: int, shard: int) -> np.ndarray:
    """The blocks of shard ``shard`` of ``shards``: contiguous, near-equal ranges of block indices."""
    K = mc.block_sizes(n_samples, block_size).size
    if not 0 <= shard < shards:
        raise ValueError(f"shard must be in [0, {shards}), got {shard}")
    if shards > K:
        raise ValueError(f"montecarlo.shards = {shards} exceeds the {K} blocks of samples / block_size")
    return np.array_split(np.arange(K), shards)[shard]


def scene_inputs(scene: pd.DataFrame) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(point_ids (N,), pixel means (N, 4), pixel covariances (N, 4, 4))`` of a scene table."""
    mu = scene[["uL_px", "vL_px", "uR_px", "vR_px"]].to_numpy(dtype=float)
    cov = pixel_covariance(scene["sigma_px"].to_numpy(), scene["corr_u"].to_numpy(), scene["corr_v"].to_numpy())
    return scene["point_id"].to_numpy(dtype=np.int64), mu, cov


def rig_groups(scene: pd.DataFrame):
    """Yield ``(row positions, model)`` for each distinct rig of a scene, in first-appearance order."""
    keys = scene[RIG_COLUMNS].astype(str).agg("|".join, axis=1)
    for key in dict.fromkeys(keys):
        rows = np.flatnonzero((keys == key).to_numpy())
        yield rows, model_of(scene.iloc[rows[0]])


def _stats_frame(point_ids, index_name, index, stats: mc.BlockStats) -> pd.DataFrame:
    N, K = stats.count.shape
    df = pd.DataFrame({"point_id": np.repeat(point_ids, K), index_name: np.tile(index, N)})
    df["count"] = stats.count.ravel()
    df["rejected"] = stats.rejected.ravel()
    for a in range(3):
        df[io.vec_columns("mean")[a]] = stats.mean[:, :, a].ravel()
    for name, (i, j) in zip(_STAT_COLS[3:], io.COV_PAIRS):
        df[name] = stats.m2[:, :, i, j].ravel()
    return df


def _stats_from_frame(df: pd.DataFrame, index_name: str) -> tuple[np.ndarray, mc.BlockStats]:
    df = df.sort_values(["point_id", index_name], kind="stable")
    pids = df["point_id"].unique()
    idx = df[index_name].unique()
    idx.sort()
    N, K = pids.size, idx.size
    if len(df) != N * K:
        raise ValueError(f"statistics table is not a full point x {index_name} grid ({len(df)} rows for {N} x {K})")
    mean = df[io.vec_columns("mean")].to_numpy().reshape(N, K, 3)
    m2 = np.empty((N, K, 3, 3))
    for name, (i, j) in zip(_STAT_COLS[3:], io.COV_PAIRS):
        m2[:, :, i, j] = m2[:, :, j, i] = df[name].to_numpy().reshape(N, K)
    return pids, mc.BlockStats(idx.astype(np.int64), df["count"].to_numpy().reshape(N, K),
                               df["rejected"].to_numpy().reshape(N, K), mean, m2)


def mc_shard(scene: pd.DataFrame, seed: int, samples: int, block_size: int, shards: int, shard: int) -> pd.DataFrame:
    """Per point, the mergeable statistics of the blocks of one shard (table ``mc_shard``)."""
    name = scene["scenario"].iloc[0]
    blocks = shard_blocks(samples, block_size, shards, shard)
    pids, mu, cov = scene_inputs(scene)
    parts = []
    t0 = time.perf_counter()
    total = len(scene) * int(mc.block_sizes(samples, block_size)[blocks].sum())
    done = [0]

    def progress(points_done, samples_done):
        log.info("scenario %s shard %d: %d/%d points, %d/%d samples, %.1f s",
                 name, shard, done[0] + points_done, len(scene), samples_done, total, time.perf_counter() - t0)

    for rows, model in rig_groups(scene):
        st = mc.block_statistics(model.triangulate, mu[rows], cov[rows], samples, (seed, scenario_key(name)),
                                 block_size, blocks=blocks, point_ids=pids[rows], progress=progress)
        done[0] += rows.size
        parts.append(_stats_frame(pids[rows], "block", blocks, st))
    return pd.concat(parts, ignore_index=True).sort_values(["point_id", "block"], kind="stable").reset_index(drop=True)


def mc_merge(shards: list[pd.DataFrame], samples: int, block_size: int, groups: int,
             unstable_rel_se: float) -> tuple[pd.DataFrame, pd.DataFrame]:
    """Merge shard tables exactly, in block order; return the ``montecarlo`` and ``mc_groups`` tables.

    A point is flagged ``moments_unstable`` when the jackknife relative standard
    error of its depth variance exceeds ``unstable_rel_se`` (heavy tails near
    d = 0 make the truncated variance dominated by rare samples).
    """
    pids, stats = _stats_from_frame(pd.concat(shards, ignore_index=True), "block")
    K = mc.block_sizes(samples, block_size).size
    if not np.array_equal(stats.blocks, np.arange(K)):
        missing = sorted(set(range(K)) - set(stats.blocks.tolist()))
        raise ValueError(f"shards do not cover every block exactly once (missing blocks {missing[:10]})")
    res = mc.finalise(stats, groups)
    out = pd.DataFrame({"point_id": pids, "n_used": res.n_used, "n_rejected": res.n_rejected,
                        "rejected_fraction": res.rejected_fraction})
    for a, c in enumerate(io.vec_columns("mean")):
        out[c] = res.mean[:, a]
    out = out.assign(**io.cov_to_columns(res.cov, "cov"))
    for a, c in enumerate(io.vec_columns("mean_se")):
        out[c] = res.mean_se[:, a]
    out = out.assign(**io.cov_to_columns(res.cov_se, "cov_se"))
    out["var_z_rel_se"] = res.var_z_rel_se
    out["moments_unstable"] = res.depth_variance_unstable(unstable_rel_se)
    return out, _stats_frame(pids, "group", res.groups.blocks, res.groups)


def mc_from_tables(mc_df: pd.DataFrame, groups_df: pd.DataFrame) -> mc.MonteCarloMoments:
    """Rebuild :class:`~stereo_uq.montecarlo.MonteCarloMoments` from the merged tables."""
    mc_df = mc_df.sort_values("point_id")
    _, groups = _stats_from_frame(groups_df, "group")
    return mc.MonteCarloMoments(
        mean=mc_df[io.vec_columns("mean")].to_numpy(), cov=io.cov_from_columns(mc_df, "cov"),
        mean_se=mc_df[io.vec_columns("mean_se")].to_numpy(), cov_se=io.cov_from_columns(mc_df, "cov_se"),
        n_used=mc_df["n_used"].to_numpy(), n_rejected=mc_df["n_rejected"].to_numpy(), groups=groups)


def propagate_points(fn, model, mu, cov, rows, kw, pids, mean_y, cov_y, secs, failure, label):
    """Propagate ``rows`` with ``fn`` into the output arrays; isolate points where it is undefined.

    The vectorised call is timed (best of 3) for ``secs``. If it raises
    ``ValueError`` (e.g. an evaluation point with d <= 0), every point is
    retried alone and the failing ones get their reason in ``failure`` and NaN
    moments; the other points are unaffected.
    """
    call = lambda r: fn(model.triangulate, mu[r], cov[r], **kw)  # noqa: E731
    try:
        best = np.inf
        for _ in range(3):
            t0 = time.perf_counter()
            m, C = call(rows)
            best = min(best, time.perf_counter() - t0)
        mean_y[rows], cov_y[rows], secs[rows] = m, C, best / rows.size
    except ValueError:
        for r in rows:
            t0 = time.perf_counter()
            try:
                m, C = call(np.array([r]))
                mean_y[r], cov_y[r] = m[0], C[0]
            except ValueError as exc:
                failure[r] = str(exc).replace("point(s) [0]", f"point {int(pids[r])}")
                log.warning("%s undefined at point %d: %s", label, pids[r], failure[r])
            secs[r] = time.perf_counter() - t0


def propagate_scene(scene: pd.DataFrame, method: str, params: dict, variant: str = "default") -> pd.DataFrame:
    """Propagate every point of a scene with one method (table ``propagated``).

    ``seconds_per_point`` is the wall-clock time of the vectorised call for the
    point's rig group divided by the group size (best of 3 repeats). Where the
    method is undefined at a point (it raises ``ValueError``, e.g. a sigma point
    or quadrature node with d <= 0) the row has ``valid = False``, the reason
    in ``failure``, and NaN moments; the other points are unaffected.
    """
    if method not in PROPAGATORS:
        raise ValueError(f"unknown method {method!r}; known: {sorted(PROPAGATORS)}")
    fn, needs = PROPAGATORS[method]
    pids, mu, cov = scene_inputs(scene)
    mean_y = np.full((len(scene), 3), np.nan)
    cov_y = np.full((len(scene), 3, 3), np.nan)
    secs = np.empty(len(scene))
    failure = np.full(len(scene), "", dtype=object)
    for rows, model in rig_groups(scene):
        kw = {k: model.derivative(k) for k in needs}
        kw.update(params)
        propagate_points(fn, model, mu, cov, rows, kw, pids, mean_y, cov_y, secs, failure, method)
    out = pd.DataFrame({"point_id": pids, "method": method, "variant": variant})
    for a, c in enumerate(io.vec_columns("mean")):
        out[c] = mean_y[:, a]
    out = out.assign(**io.cov_to_columns(cov_y, "cov"))
    out["seconds_per_point"] = secs
    out["valid"] = failure == ""
    out["failure"] = failure.astype(str)
    return out


def scene_metrics(scene: pd.DataFrame, mc_df: pd.DataFrame, groups_df: pd.DataFrame,
                  propagated: list[pd.DataFrame], seed: int, samples: int, block_size: int,
                  coverage_samples: int, level: float) -> pd.DataFrame:
    """Every metric per point x method (and variant) with its MC uncertainty.

    Rows where the method is undefined (``valid = False`` in its propagated
    table) have ``method_valid = False`` and NaN metrics.
    Moment metrics carry jackknife standard errors (``*_se``); coverage is the
    fraction of the run's first ``coverage_samples`` samples (re-drawn with the
    same seeds) inside the method's ``level`` ellipsoid, with its binomial s.e.
    Depth quantiles and inverse-depth moments come from the same samples.
    """
    name = scene["scenario"].iloc[0]
    res = mc_from_tables(mc_df, groups_df)
    pids, mu, cov = scene_inputs(scene)
    if not np.array_equal(np.sort(mc_df["point_id"].to_numpy()), pids):
        raise ValueError(f"scenario {name}: Monte Carlo table does not match the scene's points")
    prop = pd.concat(propagated, ignore_index=True).sort_values(["method", "variant", "point_id"], kind="stable")
    keys = list(dict.fromkeys(zip(prop["method"], prop["variant"])))
    gauss, valid = {}, {}
    for method, variant in keys:
        p = prop[(prop["method"] == method) & (prop["variant"] == variant)]
        valid[(method, variant)] = p["valid"].to_numpy()
        gm, gc = np.array(p[io.vec_columns("mean")].to_numpy()), io.cov_from_columns(p, "cov")
        # invalid rows get a placeholder Gaussian (the MC one) so that batched code runs;
        # every metric of such a row is then replaced by NaN with method_valid = False
        gm[~valid[(method, variant)]] = res.mean[~valid[(method, variant)]]
        gc[~valid[(method, variant)]] = res.cov[~valid[(method, variant)]]
        gauss[(method, variant)] = (gm, gc)
    # sample diagnostics, rig group by rig group
    N = len(scene)
    coverage = {k: np.empty(N) for k in keys}
    n_cov = np.empty(N, np.int64)
    quant = np.empty((N, 3))
    inv_mean, inv_std = np.empty(N), np.empty(N)
    for rows, model in rig_groups(scene):
        d = mc.sample_diagnostics(model.triangulate, mu[rows], cov[rows], samples, (seed, scenario_key(name)),
                                  block_size, coverage_samples,
                                  {k: (g[0][rows], g[1][rows]) for k, g in gauss.items()}, level=level,
                                  point_ids=pids[rows])
        for k in keys:
            coverage[k][rows] = d["coverage"][k]
        n_cov[rows], quant[rows] = d["n"], d["depth_quantiles_m"]
        inv_mean[rows], inv_std[rows] = d["inv_depth_mean"], d["inv_depth_std"]
    frames = []
    unstable = mc_df.sort_values("point_id")["moments_unstable"].to_numpy()
    base = scene[["point_id", "sweep", "sweep_value", "geometry", "x_true_m", "z_true_m", "d_over_sigma_d",
                  "sigma_px", "baseline_m", "focal_px"]].reset_index(drop=True)
    # semi-analytic reference (rectified rigs only): where do MC and quadrature agree?
    ref_mean, ref_std = np.full(N, np.nan), np.full(N, np.nan)
    ref_ok = (scene["geometry"] == "rectified").to_numpy()
    for rows, model in rig_groups(scene):
        if model.geometry == "rectified":
            rm, rc, _ = rectified_moments(model.rectified, mu[rows], cov[rows], d_min=REFERENCE_D_MIN_PX)
            ref_mean[rows], ref_std[rows] = rm[:, 2], np.sqrt(rc[:, 2, 2])
    for k in keys:
        m, C = gauss[k]
        met = metrics_with_uncertainty(m, C, res)
        df = base.copy()
        df.insert(0, "scenario", name)
        df["method"], df["variant"] = k
        for col, v in met.items():
            df[col] = v
        df["coverage"] = coverage[k]
        df["coverage_se"] = np.sqrt(np.clip(coverage[k] * (1 - coverage[k]), 1e-300, None) / n_cov)
        v = valid[k]
        df["method_valid"] = v
        for col in list(met) + ["coverage", "coverage_se"]:
            df.loc[~v, col] = np.nan
        df["coverage_level"] = level
        df["coverage_samples"] = n_cov
        df["mc_mean_z_m"] = res.mean[:, 2]
        df["mc_mean_z_se_m"] = res.mean_se[:, 2]
        df["mc_std_z_m"] = np.sqrt(res.cov[:, 2, 2])
        df["method_mean_z_m"] = np.where(v, m[:, 2], np.nan)
        df["method_std_z_m"] = np.where(v, np.sqrt(C[:, 2, 2]), np.nan)
        df["rejected_fraction"] = res.rejected_fraction
        df["moments_unstable"] = unstable
        df["depth_q025_m"], df["depth_median_m"], df["depth_q975_m"] = quant.T
        df["ref_available"] = ref_ok
        df["ref_mean_z_m"], df["ref_std_z_m"] = ref_mean, ref_std
        df["mc_minus_ref_z_in_se"] = (res.mean[:, 2] - ref_mean) / res.mean_se[:, 2]
        df["inv_depth_mean_per_m"], df["inv_depth_std_per_m"] = inv_mean, inv_std
        frames.append(df)
    return pd.concat(frames, ignore_index=True)



def ut_parameter_study(scene: pd.DataFrame, mc_df: pd.DataFrame, groups_df: pd.DataFrame, alphas, betas,
                       kappas) -> pd.DataFrame:
    """The UT on every point for every (alpha, beta, kappa) of the grid, with moment metrics vs MC.

    The schema keeps kappa > -4, so ``n + lambda > 0`` for every combination.
    Rows: point x combination, with every moment metric of
    :func:`~stereo_uq.metrics.metrics_with_uncertainty`; where the UT is
    undefined (a sigma point with d <= 0, e.g. large alpha far away) the row has
    ``method_valid = False`` and NaN metrics.
    """
    res = mc_from_tables(mc_df, groups_df)
    pids, mu, cov = scene_inputs(scene)
    unstable = mc_df.sort_values("point_id")["moments_unstable"].to_numpy()
    frames = []
    for a in alphas:
        for b in betas:
            for k in kappas:
                N = len(scene)
                m, C = np.full((N, 3), np.nan), np.full((N, 3, 3), np.nan)
                secs, failure = np.empty(N), np.full(N, "", dtype=object)
                for rows, model in rig_groups(scene):
                    propagate_points(unscented, model, mu, cov, rows, dict(alpha=a, beta=b, kappa=k), pids,
                                      m, C, secs, failure, f"UT(alpha={a:g}, beta={b:g}, kappa={k:g})")
                ok = failure == ""
                # undefined points: placeholder MC moments for the batched metrics, then NaN
                m[~ok], C[~ok] = res.mean[~ok], res.cov[~ok]
                met = metrics_with_uncertainty(m, C, res)
                for col in met:
                    met[col] = np.where(ok, met[col], np.nan)
                df = scene[["point_id", "z_true_m", "d_over_sigma_d"]].reset_index(drop=True).copy()
                df["alpha"], df["beta"], df["kappa"] = float(a), float(b), float(k)
                df["moments_unstable"] = unstable
                df["method_valid"] = ok
                for col, v in met.items():
                    df[col] = v
                frames.append(df)
    return pd.concat(frames, ignore_index=True)
