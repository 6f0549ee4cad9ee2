"""The Monte Carlo stage of the pipeline: one shard's blocks of one scenario (no Snakemake imports).

Layer: pipeline. Apart from :mod:`stereo_uq.pipeline.stages` so that the shard jobs run (and are hashed for
reruns, :func:`stereo_uq.core.sourcehash.code_sha256`) without the propagators: a shard draws samples and sums
them; merging the shards (:func:`stereo_uq.pipeline.stages.mc_merge`) needs the second-order Taylor moments of
the control variate.
"""

from __future__ import annotations

import logging
import time

import numpy as np
import pandas as pd

from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth import variance_reduction as vr
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.groundtruth.settings import MonteCarloSettings
from stereo_uq.pipeline import frames
from stereo_uq.pipeline.scenes import rig_groups, scene_inputs
from stereo_uq.propagation.calibrated import calibrated

__all__ = ["mc_shard", "shard_table"]

log = logging.getLogger("stereo_uq")


def shard_table(estimator: str) -> str:
    """The table name of a Monte Carlo shard: ``mc_shard`` (plain) or ``mc_shard_cv`` (control variate)."""
    return {"plain": "mc_shard", "control_variate": "mc_shard_cv"}[estimator]


def mc_shard(scene: pd.DataFrame, settings: MonteCarloSettings, shards: int, shard: int, blocks=None,
             keep: dict | None = None) -> pd.DataFrame:
    """Per point, the mergeable statistics of the blocks of one shard, on the declared estimand
    ``d > settings.d_min_px`` (samples outside it are rejected and counted).

    ``blocks`` (default: the shard's, :meth:`MonteCarloSettings.shard_blocks`) overrides which blocks are drawn;
    ``keep`` (plain estimator) collects the samples' images (:func:`stereo_uq.groundtruth.montecarlo.block_statistics`).

    ``settings.estimator = "plain"`` gives table ``mc_shard``; ``"control_variate"`` (rectified scenes)
    draws antithetic blocks and gives table ``mc_shard_cv``: the plain statistics of those samples plus
    the control-variate terms (:mod:`stereo_uq.groundtruth.variance_reduction`).
    """
    geometries = set(scene["geometry"])
    if settings.estimator == "control_variate" and geometries != {"rectified"}:
        raise ValueError(f"the control-variate estimator needs a rectified scene, got geometry {sorted(geometries)}")
    name = scene["scenario"].iloc[0]
    blocks = settings.shard_blocks(shards, shard) if blocks is None else np.asarray(blocks, dtype=np.int64)
    if keep is not None and settings.estimator != "plain":
        raise ValueError("keep: only the plain estimator draws the samples the diagnostics judge")
    pids, mu, cov = scene_inputs(scene)
    parts = []
    t0 = time.perf_counter()
    total = len(scene) * int(mc.block_sizes(settings.samples, settings.block_size)[blocks].sum())
    done = [0]

    def progress(points_done, samples_done):
        log.info("scenario %s shard %d: %d/%d points, %d/%d samples, %.1f s",
                 name, shard, done[0] + points_done, len(scene), samples_done, total, time.perf_counter() - t0)

    key = scenario_seed(settings.seed, name)
    for rows, model in rig_groups(scene):
        model, mu_r, cov_r = calibrated(model, mu[rows], cov[rows], settings.calibration)
        func = model.conditioned(settings.d_min_px)
        args = (mu_r, cov_r, settings.samples, key, settings.block_size)
        if settings.estimator == "control_variate":
            st, cv = vr.cv_block_statistics(func, model.jacobian(mu[rows]), model.hessian(mu[rows]), *args,
                                            blocks=blocks, point_ids=pids[rows], progress=progress)
            frame = frames.block_stats_frame(pids[rows], "block", blocks, st).merge(
                frames.cv_stats_frame(pids[rows], cv), on=["point_id", "block"], validate="1:1")
        else:
            st = mc.block_statistics(func, *args, blocks=blocks, point_ids=pids[rows], progress=progress,
                                     noise=settings.noise, keep=keep)
            frame = frames.block_stats_frame(pids[rows], "block", blocks, st)
        done[0] += rows.size
        parts.append(frame)
    return pd.concat(parts, ignore_index=True).sort_values(["point_id", "block"], kind="stable").reset_index(drop=True)
