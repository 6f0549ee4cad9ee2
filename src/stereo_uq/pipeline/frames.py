"""Monte Carlo statistics <-> the pipeline's tables (``mc_shard``, ``mc_shard_cv``, ``mc_groups``,
``montecarlo``).

Layer: pipeline. The table schemas and Parquet I/O are :mod:`stereo_uq.pipeline.store`'s; the statistics
are :mod:`stereo_uq.groundtruth.montecarlo`'s and :mod:`stereo_uq.groundtruth.variance_reduction`'s: this module joins the
two, so that neither imports the other.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from stereo_uq.groundtruth.montecarlo import BlockStats, MonteCarloMoments
from stereo_uq.groundtruth.variance_reduction import CVStats
from stereo_uq.pipeline.schemas import AXES, COV_PAIRS, cov_columns, cov_from_columns, vec_columns

__all__ = ["block_stats_frame", "block_stats_from_frame", "cv_stats_frame", "cv_stats_from_frame", "loo_frame",
           "mc_from_tables"]

_STAT_COLS = vec_columns("mean") + [f"m2_{AXES[i]}{AXES[j]}_m2" for i, j in COV_PAIRS]
_CV_COLS = vec_columns("cv_u") + cov_columns("cv_u2")


def block_stats_frame(point_ids, index_name, index, stats) -> pd.DataFrame:
    N, K = stats.count.shape
    df = pd.DataFrame({"point_id": np.repeat(point_ids, K), index_name: np.tile(index, N)})
    df["count"] = stats.count.ravel()
    df["rejected"] = stats.rejected.ravel()
    for a in range(3):
        df[vec_columns("mean")[a]] = stats.mean[:, :, a].ravel()
    for name, (i, j) in zip(_STAT_COLS[3:], COV_PAIRS):
        df[name] = stats.m2[:, :, i, j].ravel()
    return df


def block_stats_from_frame(df: pd.DataFrame, index_name: str):
    df = df.sort_values(["point_id", index_name], kind="stable")
    pids = df["point_id"].unique()
    idx = df[index_name].unique()
    idx.sort()
    N, K = pids.size, idx.size
    if len(df) != N * K:
        raise ValueError(f"statistics table is not a full point x {index_name} grid ({len(df)} rows for {N} x {K})")
    mean = df[vec_columns("mean")].to_numpy().reshape(N, K, 3)
    m2 = np.empty((N, K, 3, 3))
    for name, (i, j) in zip(_STAT_COLS[3:], COV_PAIRS):
        m2[:, :, i, j] = m2[:, :, j, i] = df[name].to_numpy().reshape(N, K)
    return pids, BlockStats(idx.astype(np.int64), df["count"].to_numpy().reshape(N, K),
                               df["rejected"].to_numpy().reshape(N, K), mean, m2)


def cv_stats_frame(point_ids, cv) -> pd.DataFrame:
    N, K = cv.drawn.shape
    df = pd.DataFrame({"point_id": np.repeat(point_ids, K), "block": np.tile(cv.blocks, N),
                       "drawn": cv.drawn.ravel()})
    for a, c in enumerate(_CV_COLS[:3]):
        df[c] = cv.u[:, :, a].ravel()
    for c, (i, j) in zip(_CV_COLS[3:], COV_PAIRS):
        df[c] = cv.u2[:, :, i, j].ravel()
    return df


def cv_stats_from_frame(df: pd.DataFrame):
    df = df.sort_values(["point_id", "block"], kind="stable")
    N, K = df["point_id"].nunique(), df["block"].nunique()
    u2 = np.empty((N, K, 3, 3))
    for c, (i, j) in zip(_CV_COLS[3:], COV_PAIRS):
        u2[:, :, i, j] = u2[:, :, j, i] = df[c].to_numpy().reshape(N, K)
    return CVStats(np.sort(df["block"].unique()).astype(np.int64), df["drawn"].to_numpy().reshape(N, K),
                      df[_CV_COLS[:3]].to_numpy().reshape(N, K, 3), u2)


def loo_frame(point_ids, res) -> pd.DataFrame:
    """Table ``mc_groups``: per point and jackknife group, the moments with that group left out."""
    N, G = res.loo_mean.shape[:2]
    df = pd.DataFrame({"point_id": np.repeat(point_ids, G), "group": np.tile(np.arange(G), N)})
    for a, c in enumerate(vec_columns("loo_mean")):
        df[c] = res.loo_mean[:, :, a].ravel()
    for c, (i, j) in zip(cov_columns("loo_cov"), COV_PAIRS):
        df[c] = res.loo_cov[:, :, i, j].ravel()
    return df


def mc_from_tables(mc_df: pd.DataFrame, groups_df: pd.DataFrame):
    """Rebuild :class:`~stereo_uq.groundtruth.montecarlo.MonteCarloMoments` from the merged tables."""
    mc_df = mc_df.sort_values("point_id")
    g = groups_df.sort_values(["point_id", "group"], kind="stable")
    N, G = len(mc_df), int(g["group"].nunique())
    if len(g) != N * G or not np.array_equal(g["point_id"].unique(), mc_df["point_id"].to_numpy()):
        raise ValueError(f"leave-one-out table is not a full point x group grid ({len(g)} rows for {N} x {G})")
    loo_mean = g[vec_columns("loo_mean")].to_numpy().reshape(N, G, 3)
    loo_cov = cov_from_columns(g, "loo_cov").reshape(N, G, 3, 3)
    return MonteCarloMoments(
        mean=mc_df[vec_columns("mean")].to_numpy(), cov=cov_from_columns(mc_df, "cov"),
        mean_se=mc_df[vec_columns("mean_se")].to_numpy(), cov_se=cov_from_columns(mc_df, "cov_se"),
        n_used=mc_df["n_used"].to_numpy(), n_rejected=mc_df["n_rejected"].to_numpy(), loo_mean=loo_mean,
        loo_cov=loo_cov, std_se=mc_df[vec_columns("std_se")].to_numpy())
