"""The stage functions of stereo_uq.pipeline.stages, each against the library call it must equal
(or an identity), on a small rectified depth sweep."""

import numpy as np
import pandas as pd
import pytest
from testdata import KITTI

from stereo_uq.evaluation.diagnostics import coverage_se
from stereo_uq.evaluation.metrics import gaussian_metrics
from stereo_uq.geometry.estimand import sigma_disparity_px
from stereo_uq.groundtruth import montecarlo as mc
from stereo_uq.groundtruth.seeding import scenario_seed
from stereo_uq.groundtruth.settings import MonteCarloSettings
from stereo_uq.pipeline import frames
from stereo_uq.pipeline import stages as pipeline
from stereo_uq.pipeline.scenes import build_scene, rig_groups, scene_inputs
from stereo_uq.propagation.propagators import gauss_hermite, unscented

SEED, SAMPLES, BLOCK, GROUPS, D_MIN = 3, 8192, 1024, 4, 0.25
MC = MonteCarloSettings(SEED, SAMPLES, BLOCK, GROUPS, D_MIN)
MC_CV = MonteCarloSettings(SEED, SAMPLES, BLOCK, GROUPS, D_MIN, "control_variate")
CONFIG = {
    "seed": SEED,
    "rig": {"focal_px": KITTI["focal_px"], "baseline_m": KITTI["baseline_m"], "cx": KITTI["cx"], "cy": KITTI["cy"],
            "image_width_px": 1242, "image_height_px": 375, "distortion": [0, 0, 0, 0, 0], "vergence_deg": 0.0},
    "noise": {"sigma_px": 0.5, "corr_u": 0.0, "corr_v": 0.0},
    "defaults": {"depth_m": 20.0, "lateral_m": 1.0, "height_m": 0.5},
    # d / sigma_d from 137 down to 3.4: Gauss-Hermite's outer nodes reach d <= 0 at the far end
    "scenarios": {"depth": {"sweep": "depth_m", "values": [4.0, 20.0, 160.0]}},
}


@pytest.fixture(scope="module")
def scene():
    return build_scene("depth", CONFIG)


@pytest.fixture(scope="module")
def merged(scene):
    shards = [pipeline.mc_shard(scene, MC, 2, s) for s in range(2)]
    return shards, pipeline.mc_merge(shards, scene, MC, 0.1)


def test_mc_stages_equal_one_library_call(scene, merged):
    shards, (moments, groups) = merged
    one = pipeline.mc_merge([pipeline.mc_shard(scene, MC, 1, 0)], scene, MC, 0.1)
    pd.testing.assert_frame_equal(one[0], moments)  # shard count does not change a bit
    pd.testing.assert_frame_equal(one[1], groups)
    pids, mu, cov = scene_inputs(scene)
    (rows, model), = rig_groups(scene)
    ref = mc.moments(model.conditioned(D_MIN), mu, cov, SAMPLES, scenario_seed(SEED, "depth"), BLOCK, GROUPS)
    np.testing.assert_array_equal(moments[["mean_x_m", "mean_y_m", "mean_z_m"]].to_numpy(), ref.mean)
    np.testing.assert_array_equal(moments["cov_zz_m2"].to_numpy(), ref.cov[:, 2, 2])
    np.testing.assert_array_equal(moments["n_rejected"].to_numpy(), ref.n_rejected)
    assert moments["n_rejected"].iloc[-1] > 0 and moments["n_rejected"].iloc[0] == 0  # only the far point loses samples
    assert len(groups) == len(scene) * GROUPS
    with pytest.raises(ValueError, match=r"shards do not cover every block exactly once \(missing blocks \[0, 1, 2"):
        pipeline.mc_merge(shards[1:], scene, MC, 0.1)
    with pytest.raises(ValueError, match="the same block appears in more than one part|not a full point"):
        pipeline.mc_merge(shards + shards[:1], scene, MC, 0.1)


def test_control_variate_stages_keep_the_plain_samples(scene):
    cv = [pipeline.mc_shard(scene, MC_CV, 2, s) for s in range(2)]
    moments, _ = pipeline.mc_merge(cv, scene, MC_CV, 0.1)
    one, _ = pipeline.mc_merge([pipeline.mc_shard(scene, MC_CV, 1, 0)], scene, MC_CV, 0.1)
    pd.testing.assert_frame_equal(one, moments)  # the control variate does not depend on the shard count either
    used = moments["estimator"].to_numpy()
    assert set(used) <= {"plain", "control_variate"}
    # the estimator kept at each point is the more precise one: its variance-reduction factor is >= 1
    assert (moments.loc[used == "control_variate", "variance_reduction_var_z"] >= 1).all()
    assert used[0] == "control_variate"  # d / sigma_d = 137: the Taylor control variate is nearly exact
    with pytest.raises(ValueError, match="the scene's points do not match the shards'"):
        pipeline.mc_merge(cv, scene.iloc[:2], MC_CV, 0.1)
    with pytest.raises(ValueError, match="estimator must be one of"):
        MonteCarloSettings(SEED, SAMPLES, BLOCK, GROUPS, D_MIN, "antithetic")
    with pytest.raises(ValueError, match="montecarlo.estimator must be one of"):
        pipeline.effective_estimator("antithetic", "rectified")


def test_propagate_scene_equals_the_propagator_and_isolates_undefined_points(scene):
    pids, mu, cov = scene_inputs(scene)
    (_, model), = rig_groups(scene)
    gh = pipeline.propagate_scene(scene, "gauss_hermite", {"order": 5})
    assert gh["valid"].tolist() == [True, True, False]
    assert "not finite at the Gauss-Hermite nodes of point 2" in gh["failure"].iloc[2]
    assert np.isnan(gh.loc[2, ["mean_z_m", "cov_zz_m2"]].to_numpy(dtype=float)).all()
    m, C = gauss_hermite(model.triangulate, mu[:2], cov[:2], order=5)
    np.testing.assert_array_equal(gh.loc[:1, ["mean_x_m", "mean_y_m", "mean_z_m"]].to_numpy(), m)
    np.testing.assert_array_equal(gh.loc[:1, "cov_xz_m2"].to_numpy(), C[:, 0, 2])
    assert not any("second" in c for c in gh.columns)  # no wall-clock column: the table is the same bits every run
    ut = pipeline.propagate_scene(scene, "unscented", {"alpha": 1.0, "beta": 2.0, "kappa": 0.0})
    m, C = unscented(model.triangulate, mu, cov, alpha=1.0, beta=2.0, kappa=0.0)
    np.testing.assert_array_equal(ut[["mean_x_m", "mean_y_m", "mean_z_m"]].to_numpy(), m)
    inv = pipeline.propagate_scene(scene, "inverse_depth", {})
    assert (inv["representation"] == "inverse_depth").all()
    np.testing.assert_allclose(inv["mean_z_m"], 1 / scene["z_true_m"], rtol=1e-12)  # rho = 1/Z at the mean
    with pytest.raises(ValueError, match="unknown method 'ekf'"):
        pipeline.propagate_scene(scene, "ekf", {})


@pytest.fixture(scope="module")
def metric_rows(scene, merged):
    _, (moments, groups) = merged
    props = [pipeline.propagate_scene(scene, "linearised", {}),
             pipeline.propagate_scene(scene, "gauss_hermite", {"order": 5})]
    return pipeline.scene_metrics(scene, moments, groups, props, MC, 4096, 0.95)


def test_scene_metrics_equal_direct_computations(scene, merged, metric_rows):
    _, (moments, groups) = merged
    from stereo_uq.pipeline import schemas

    res = frames.mc_from_tables(moments, groups)
    lin = metric_rows[metric_rows["method"] == "linearised"].reset_index(drop=True)
    prop = pipeline.propagate_scene(scene, "linearised", {})
    direct = gaussian_metrics(prop[schemas.vec_columns("mean")].to_numpy(), schemas.cov_from_columns(prop, "cov"),
                              res.mean, res.cov)
    for k in ("kl_mc_method_nats", "hellinger", "std_ratio_z", "mean_err_z_m"):
        np.testing.assert_allclose(lin[k], direct[k], rtol=1e-12, err_msg=k)
    np.testing.assert_allclose(lin["coverage_se"], coverage_se(lin["coverage"], lin["coverage_samples"]))
    n = lin["coverage_samples"]  # accepted among the first 4096 drawn: all of them but at the far point
    assert n.tolist()[:2] == [4096, 4096] and 3500 < n.iloc[2] < 4096
    np.testing.assert_allclose(lin["coverage_se"], np.sqrt(lin["coverage"] * (1 - lin["coverage"]) / n), rtol=1e-12)
    assert ((lin["coverage"] > 0.5) & (lin["coverage"] <= 1)).all()
    assert lin["method_valid"].all() and lin["hellinger_available"].all()
    assert 0 <= lin["hellinger_exact"].iloc[0] < 0.05 < lin["hellinger_exact"].iloc[2] <= 1  # Gaussian near, not far
    sd = sigma_disparity_px(0.5)
    np.testing.assert_allclose(lin["d_over_sigma_d"], KITTI["focal_px"] * KITTI["baseline_m"] / scene["z_true_m"] / sd)
    # the far Gauss-Hermite row is undefined: NaN metrics, never a silent number
    gh = metric_rows[metric_rows["method"] == "gauss_hermite"].reset_index(drop=True)
    assert gh["method_valid"].tolist() == [True, True, False]
    assert gh.loc[2, ["kl_mc_method_nats", "coverage", "hellinger_exact"]].isna().all()
    # the MC columns are the MC table's, whichever method the row is for
    np.testing.assert_array_equal(gh["mc_mean_z_m"], moments["mean_z_m"])


def test_ut_parameter_study_default_combination_equals_the_unscented_rows(scene, merged):
    _, (moments, groups) = merged
    study = pipeline.ut_parameter_study(scene, moments, groups, [1.0, 1e-3], [2.0], [0.0])
    ut = pipeline.propagate_scene(scene, "unscented", {"alpha": 1.0, "beta": 2.0, "kappa": 0.0})
    rows = pipeline.scene_metrics(scene, moments, groups, [ut], MC, 2048, 0.95)
    default = study[study["alpha"] == 1.0].reset_index(drop=True)
    for k in ("kl_mc_method_nats", "forstner", "mean_err_z_m", "kl_mc_method_nats_se"):
        np.testing.assert_array_equal(default[k], rows[k], err_msg=k)
    assert len(study) == 2 * len(scene) and study["method_valid"].all()


def test_fused_diagnostics_reuse_the_moments_samples_bit_for_bit(scene, merged):
    """Where the diagnostics judge every block, the metrics job draws them once (the shards draw none): the
    moments from those blocks and the metrics from the kept images equal the two-pass route's, every bit."""
    shards, (moments, groups) = merged
    kept = {}
    drawn = pipeline.mc_shard(scene, MC, 1, 0, keep=kept)
    empty = [pipeline.mc_shard(scene, MC, 2, s, blocks=[]) for s in range(2)]
    assert all(len(e) == 0 for e in empty)
    m_f, g_f = pipeline.mc_merge(empty + [drawn], scene, MC, 0.1)
    pd.testing.assert_frame_equal(m_f, moments)
    pd.testing.assert_frame_equal(g_f, groups)
    assert sorted(kept) == [(p, k) for p in scene_inputs(scene)[0] for k in range(SAMPLES // BLOCK)]
    props = [pipeline.propagate_scene(scene, "linearised", {}), pipeline.propagate_scene(scene, "unscented", {})]
    two_pass = pipeline.scene_metrics(scene, moments, groups, props, MC, SAMPLES, 0.95)
    fused = pipeline.scene_metrics(scene, m_f, g_f, props, MC, SAMPLES, 0.95, triangulated=kept)
    pd.testing.assert_frame_equal(fused, two_pass)
    assert two_pass["coverage"].notna().any()
    with pytest.raises(ValueError, match="only the plain estimator"):
        pipeline.mc_shard(scene, MC_CV, 1, 0, keep={})
    with pytest.raises(KeyError):  # a block the kept images do not hold is not silently drawn
        pipeline.scene_metrics(scene, m_f, g_f, props, MC, SAMPLES, 0.95, triangulated={})
