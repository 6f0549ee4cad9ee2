"""The Parquet tables' schemas: one column list per table (names carry units), the schema version, and the
helpers that lay a covariance out as its six upper-triangle columns (:mod:`stereo_uq.pipeline.store` writes
and checks them)."""
from __future__ import annotations

import numpy as np
import pandas as pd
import pyarrow as pa

from stereo_uq.evaluation.metrics import METRIC_COLUMNS
from stereo_uq.evaluation.thresholds import CURVE_LEVELS, level_column

__all__ = [
    "SCHEMAS", "SCHEMA_VERSION", "COV_PAIRS", "AXES", "cov_to_columns", "cov_from_columns", "cov_columns",
    "vec_columns",
]

SCHEMA_VERSION = "11"  # 4: every table has a schema; 5: real-data tables; 6: regime_curves; 7: calibration_share;
# 8: regime_curves keyed by noise_model and corr_u, calibration_rigs, regime_invariance; 9: regime_curves keyed by
# input_dim and yaw_ratio too (the calibrated curves); 10: and by scale_ratio, sqrt((sigma_f/f)^2 + (sigma_b/b)^2),
# and axis_offset; 11: and by cx_ratio, sigma_cx / sigma_d (the principal point's twin sets),
# and baseline_share, which parameter the scale ratio draws
AXES = ("x", "y", "z")


#: Upper-triangle pairs of a 3x3 covariance, in the stored column order.
COV_PAIRS = ((0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2))


def vec_columns(prefix: str, unit: str = "m") -> list[str]:
    return [f"{prefix}_{a}_{unit}" for a in AXES]


def cov_columns(prefix: str, unit: str = "m2") -> list[str]:
    return [f"{prefix}_{AXES[i]}{AXES[j]}_{unit}" for i, j in COV_PAIRS]


def cov_to_columns(cov: np.ndarray, prefix: str, unit: str = "m2") -> dict[str, np.ndarray]:
    """``(N, 3, 3)`` -> the 6 upper-triangle columns ``{prefix}_xx_{unit}``, ..."""
    return {name: cov[:, i, j] for name, (i, j) in zip(cov_columns(prefix, unit), COV_PAIRS)}


def cov_from_columns(df: pd.DataFrame, prefix: str, unit: str = "m2") -> np.ndarray:
    """Inverse of :func:`cov_to_columns`: rebuild symmetric ``(N, 3, 3)``."""
    N = len(df)
    C = np.empty((N, 3, 3))
    for name, (i, j) in zip(cov_columns(prefix, unit), COV_PAIRS):
        C[:, i, j] = C[:, j, i] = df[name].to_numpy(dtype=float)
    return C


def _f(names):
    return [(n, pa.float64()) for n in names]


def _i(names):
    return [(n, pa.int64()) for n in names]


def _s(names):
    return [(n, pa.string()) for n in names]


def _b(names):
    return [(n, pa.bool_()) for n in names]


_STATS = _i(["count", "rejected"]) + _f(vec_columns("mean")) + _f(cov_columns("m2"))


#: The moment metrics of :func:`stereo_uq.evaluation.metrics.metrics_with_uncertainty`: each of
#: :data:`stereo_uq.evaluation.metrics.METRIC_COLUMNS` with its jackknife ``_se``, then the two errors in s.e. units.
_MOMENT_METRICS = _f([c + s for s in ("", "_se") for c in METRIC_COLUMNS] + ["mean_err_z_in_se", "mean_err_mahal_in_se"])


#: One row of :func:`stereo_uq.evaluation.thresholds.trust_thresholds`, with the depths of
#: :func:`stereo_uq.evaluation.thresholds.regime_table`.
_THRESHOLD = (_s(["method", "variant", "criterion", "role"]) + _f(["limit", "threshold", "threshold_low", "threshold_high"])
              + _s(["status"]) + _f(["range_min", "range_max", "depth_m", "depth_low_m", "depth_high_m"]))


SCHEMAS: dict[str, list[tuple[str, pa.DataType]]] = {
    "scene": [("scenario", pa.string()), ("sweep", pa.string()), ("sweep_value", pa.float64()), ("point_id", pa.int64())]
    + _f(["x_true_m", "y_true_m", "z_true_m", "focal_px", "baseline_m", "cx_px", "cy_px", "sigma_px",
          "corr_u", "corr_v", "vergence_deg"])
    + _f(["k1", "k2", "p1", "p2", "k3"])
    + [("geometry", pa.string())]
    + _f(["uL_px", "vL_px", "uR_px", "vR_px", "disparity_px", "sigma_disparity_px", "d_over_sigma_d"]),
    "mc_shard": [("point_id", pa.int64()), ("block", pa.int64())] + _STATS,
    "mc_shard_cv": [("point_id", pa.int64()), ("block", pa.int64())] + _STATS + _i(["drawn"])
    + _f(vec_columns("cv_u")) + _f(cov_columns("cv_u2")),
    "mc_groups": [("point_id", pa.int64()), ("group", pa.int64())] + _f(vec_columns("loo_mean"))
    + _f(cov_columns("loo_cov")),
    "montecarlo": [("point_id", pa.int64())]
    + _i(["n_used", "n_rejected"])
    + _f(["rejected_fraction"])
    + _f(vec_columns("mean"))
    + _f(cov_columns("cov"))
    + _f(vec_columns("mean_se"))
    + _f(cov_columns("cov_se"))
    + _f(vec_columns("std_se"))
    + _f(["var_z_rel_se"])
    + [("moments_unstable", pa.bool_()), ("estimator", pa.string())]
    + _f(["variance_reduction_var_z", "variance_reduction_mean_z"]),
    "propagated": [("point_id", pa.int64()), ("method", pa.string()), ("variant", pa.string()),
                   ("representation", pa.string())]
    + _f(vec_columns("mean"))
    + _f(cov_columns("cov"))
    + [("valid", pa.bool_()), ("failure", pa.string())],
    # pipeline.scene_metrics: point x method, in the order that function builds its columns
    "metrics": _s(["scenario"]) + _i(["point_id"]) + _s(["sweep"]) + _f(["sweep_value"]) + _s(["geometry"])
    + _f(["x_true_m", "z_true_m", "d_over_sigma_d", "sigma_px", "baseline_m", "focal_px"])
    + _s(["method", "variant", "representation"])
    + _MOMENT_METRICS
    + _f(["coverage", "coverage_se", "hellinger_exact", "hellinger_exact_se"]) + _b(["hellinger_available"])
    + _f(["hellinger_exact_mc_gaussian", "hellinger_exact_mc_gaussian_se"]) + _b(["method_valid"])
    + _f(["coverage_level"]) + _i(["coverage_samples"])
    + _f(["estimand_d_min_px", "mc_mean_z_m", "mc_mean_z_se_m", "mc_std_z_m", "mc_std_z_se_m", "method_mean_z_m",
          "method_std_z_m", "rejected_fraction"]) + _b(["moments_unstable"])
    + _f(["depth_q025_m", "depth_median_m", "depth_q975_m"]) + _b(["ref_available"])
    + _f(["ref_mean_z_m", "ref_std_z_m", "ref_rejected_fraction", "mc_minus_ref_z_in_se", "mc_minus_ref_std_z_in_se",
          "inv_depth_mean_per_m", "inv_depth_std_per_m"]),
    "regime": _THRESHOLD,
    "estimand_sensitivity": _f(["d_min_px"]) + _THRESHOLD + _f(["removed_fraction_max"]),
    "ut_parameters": _i(["point_id"]) + _f(["z_true_m", "d_over_sigma_d", "alpha", "beta", "kappa"])
    + _b(["moments_unstable", "method_valid"]) + _MOMENT_METRICS,
    # stereo_uq.realdata.stages: every candidate feature of every scale (rejected ones with NaN measurements)
    "realdata_matches": _i(["scale"]) + _f(["x_px", "y_px", "d_measured_px", "d_true_px", "z_true_m", "error_px",
                                            "ncc", "peak_ratio"])
    + _b(["near_occlusion", "accepted"]) + _s(["reason"]),
    # stereo_uq.trust.curves: coverage at every tabulated level and the exact Hellinger distance against d / sigma_d
    "regime_curves": _s(["method", "variant"]) + _f(["d_over_sigma_d"]) + _b(["method_valid"]) + _i(["samples"])
    + _f([c for v in CURVE_LEVELS for c in (level_column(v), level_column(v, True))])
    + _f(["hellinger_exact", "hellinger_exact_se", "d_min_over_sigma_d"]) + _s(["noise_model"]) + _f(["corr_u"])
    + _i(["input_dim"]) + _f(["yaw_ratio", "scale_ratio", "axis_offset", "cx_ratio", "baseline_share"]),
    # stereo_uq.trust.curve_study.invariance_table: how far the thresholds move with the quantities the curves ignore
    "regime_invariance": _s(["quantity", "treatment", "method", "criterion"]) + _f(
        ["value", "limit", "k_base", "k", "shift_rel", "interval_rel"]),
    # stereo_uq.calibration.share.share_sweep: per sigma choice and depth, the shares of var(Z)
    "calibration_share": _s(["sigma_choice"]) + _f(["sigma_px", "depth_m", "d_over_sigma_d", "var_z_m2", "pixels",
                                                    "focal", "baseline", "cx", "cy", "yaw", "pitch", "calibration"]),
    "calibration_rigs": _s(["sigma_choice"]) + _f(["sigma_px"]) + _i(["rig"]) + _f(
        ["depth_m", "d_over_sigma_d", "systematic_error_m", "sigma_z_pixel_m", "sigma_z_ensemble_m"]) + _i(["samples"])
    + _f(["coverage_pixel", "coverage_ensemble", "interval_coverage_pixel", "interval_coverage_ensemble", "theta_focal",
          "theta_baseline", "theta_cx", "theta_cy", "theta_yaw", "theta_pitch", "coverage_level"]),
    "realdata_coverage": _s(["method", "sigma_choice"]) + _i(["scale"]) + _f(["sigma_d_px", "coverage", "coverage_se",
                                                                             "bootstrap_block_px"])
    + _i(["matches", "seeds"]),
    # stereo_uq.realdata.dense: the matcher's dense grid, every node (rejected ones with NaN measurements)
    "realdata_dense": _i(["scale"]) + _f(["x_px", "y_px", "d_measured_px", "d_true_px", "z_true_m", "error_px",
                                          "edge_distance_px"]) + _b(["accepted"]),
    # stereo_uq.realdata.screening: each sigma recipe fitted on one checkerboard half, measured on the other
    "realdata_screening": _s(["matcher"]) + _i(["scale", "block_px"]) + _s(["sigma_choice"])
    + _f(["sigma_d_px", "screen_min_edge_px", "kept_fraction", "coverage", "coverage_se", "bootstrap_block_px",
          "median_width_m", "mean_width_m"]) + _i(["matches"]),
    "realdata_reliability": _s(["matcher"]) + _i(["scale"]) + _s(["sigma_choice"])
    + _f(["nominal_level", "coverage", "coverage_se", "median_width_m", "bootstrap_block_px"]),
    "realdata_edge_classes": _s(["matcher"]) + _i(["scale"]) + _f(["edge_min_px", "edge_max_px"]) + _i(["matches"])
    + _f(["robust_sigma_d_px", "std_d_px", "frac_abs_gt_1px", "abs_error_q95_px"]),
    # stereo_uq.realdata.matchers / levels: three matchers on every scene, each model at every level
    "realdata_levels_matches": _f(["x_px", "y_px", "d_measured_px", "d_true_px", "z_true_m", "error_px",
                                   "edge_distance_px", "texture", "lr_px", "peak_ratio", "ncc"])
    + _s(["scene", "matcher"]) + _i(["scale", "nodes"]) + _f(["focal_px", "baseline_m", "doffs_px"]),
    "realdata_levels": _s(["scene_fit", "scene_test", "matcher", "model"]) + _f(
        ["level", "coverage", "coverage_se", "median_width_m", "median_half_width_px", "kept_fraction"])
    + _i(["matches"]) + _b(["held_out"]) + _f(["bootstrap_block_px", "correlation_length_px"]),
    "realdata_sparsification": _s(["scene", "matcher", "confidence"]) + _f(
        ["auc_px", "auc_optimal_px", "auc_random_px", "ratio_to_optimal"]) + _i(["matches"]),
    "realdata_per_match_models": _s(["scene_fit", "matcher", "model", "model_json"]),
    # stereo_uq.calibration.real: a real stereo calibration's parameters and their sigmas two ways (units in `unit`)
    "calibration_real": _s(["parameter", "group", "unit"]) + _f(
        ["value", "sigma_jacobian", "sigma_bootstrap", "sigma_bootstrap_se", "sigma_leave_one_out", "sigma_opencv",
         "ratio", "ratio_se", "relative_sigma_jacobian", "relative_sigma_bootstrap"]),
    "calibration_real_correlation": _s(["parameter_a", "parameter_b"]) + _f(["jacobian", "bootstrap"]),
    # the trusted depth on the real rig, with the chapter's assumed and the real calibration sigmas
    "calibration_real_verdict": _s(["sigmas", "method"]) + _f(
        ["sigma_px", "focal_px", "baseline_m", "max_depth_m", "max_depth_low_m", "max_depth_high_m"])
    + _s(["binding_criterion", "status"]) + _f(["sigma_focal_px", "sigma_baseline_m", "sigma_cx_px", "sigma_cy_px",
                                                 "sigma_yaw_deg", "sigma_pitch_deg"]),
}
