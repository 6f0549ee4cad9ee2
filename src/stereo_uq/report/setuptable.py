"""The setup table: every assumed setting of a run with its value, unit and reason.

Layer: reporting. Every number in its prose is computed from the config (a config change cannot make
it false).
"""

from __future__ import annotations

import pandas as pd

from stereo_uq.geometry.models import DEFAULT_GEOMETRY
from stereo_uq.geometry.noise import describe_spec
from stereo_uq.pipeline.plan import scenario_calibration
from stereo_uq.pipeline.scenes import sweep_values
from stereo_uq.propagation.calibrated import CalibrationSigmas
from stereo_uq.propagation.propagators import unscented_weights

__all__ = ["setup_table"]


def _deepest_point_m(config: dict) -> float:
    """The largest depth any scenario places a point at (its swept or set depth, or the default)."""
    depths = [config["defaults"]["depth_m"]]
    for sc in config["scenarios"].values():
        depths.append(sc.get("set", {}).get("depth_m", config["defaults"]["depth_m"]))
        if sc["sweep"] == "depth_m":
            depths.extend(sweep_values(sc["values"]).tolist())
    return float(max(depths))


def setup_table(config: dict) -> pd.DataFrame:
    """Every assumed setting with its value, unit and reason (all are assumptions: the chapter's
    experiment sections are not available). Every number in the prose is computed from ``config``."""
    rows = (_rig_noise_rows(config) + _point_and_estimand_rows(config) + _mc_and_ut_rows(config)
            + _metrics_rows(config) + _calibration_rows(config) + _curves_and_realdata_rows(config)
            + _scenario_rows(config))
    return pd.DataFrame(rows, columns=["group", "parameter", "value", "unit", "why (assumption)"]).astype({"value": str})


def _rig_noise_rows(config: dict) -> list:
    r, n = config["rig"], config["noise"]
    rig_why = (f"read from {r['calibration']}" if r.get("calibration")
               else "assumed: a KITTI-like rectified rig (Geiger et al. 2012, seq. 00)")
    return [
        ("rig", "focal length", r["focal_px"], "px", rig_why),
        ("rig", "baseline", r["baseline_m"], "m", rig_why),
        ("rig", "principal point cx", r["cx"], "px", rig_why),
        ("rig", "principal point cy", r["cy"], "px", rig_why),
        ("rig", "image size", f"{r['image_width_px']} x {r['image_height_px']}", "px",
         "points must project inside"),
        ("rig", "lens distortion (k1,k2,p1,p2,k3)", ", ".join(f"{v:g}" for v in r["distortion"]), "-",
         "used only by the distorted and verged geometries; rectified images are distortion-free"),
        ("rig", "vergence (total toe-in)", r["vergence_deg"], "deg", "used only by the verged geometries"),
        ("noise", "pixel noise scale (the Gaussian's std)", n["sigma_px"], "px",
         "typical sub-pixel matcher error; image noise only (chapter footnote 1)"),
        ("noise", "uL-uR correlation", n["corr_u"], "-", "independent matching errors" if n["corr_u"] == 0
         else "correlated matching errors"),
        ("noise", "vL-vR correlation", n["corr_v"], "-", "independent matching errors" if n["corr_v"] == 0
         else "correlated matching errors"),
        ("noise", "noise model of the Monte Carlo", n.get("model", "gaussian"), "-",
         "the chapter's Gaussian unless a scenario sets its own noise_model; the propagators get the model's "
         "covariance where it exists, its scale otherwise"),
        ("noise", "Student-t degrees of freedom", n.get("dof", 3.0), "-", "heavy tails of a real matcher "
         "(realdata_noise: excess kurtosis far above 0)"),
        ("noise", "outlier fraction / scale", f"{n.get('outlier_fraction', 0.1):g} / {n.get('outlier_scale', 10.0):g}",
         "- / x sigma", "a Gaussian core with gross matching errors (realdata_noise: the fraction beyond 1 px)"),
    ]


def _point_and_estimand_rows(config: dict) -> list:
    r, d = config["rig"], config["defaults"]
    d_min = config["estimand"]["d_min_px"]
    z_max = r["focal_px"] * r["baseline_m"] / d_min
    return [
        ("point", "default depth", d["depth_m"], "m", "depth of points a sweep does not move"),
        ("point", "default lateral X", d["lateral_m"], "m", "off the optical axis" if d["lateral_m"] else "on axis"),
        ("point", "default height Y", d["height_m"], "m", "off the optical axis" if d["height_m"] else "on axis"),
        ("estimand", "smallest valid disparity d_min", d_min, "px",
         "no moment of Z exists for Gaussian disparity (its density at d = 0 is positive), so every moment is of the "
         f"point conditioned on d > d_min, a matcher's valid range; d_min = {d_min:g} px keeps Z below "
         f"f b / d_min = {z_max:.4g} m ({z_max / _deepest_point_m(config):.2g} times the deepest point swept), "
         "removes a counted fraction of samples (rejected_fraction per point) and bounds every moment so that the "
         "Monte Carlo standard errors are honest at the trust boundary"),
        ("estimand", "d_min values of the sensitivity table",
         ", ".join(f"{v:g}" for v in config["estimand"]["sensitivity_d_min_px"]),
         "px", "how far the thresholds move with the estimand"),
    ]


def _mc_and_ut_rows(config: dict) -> list:
    m, ut = config["montecarlo"], config["methods"]["unscented"]
    wm0 = unscented_weights(4, ut["alpha"], ut["beta"], ut["kappa"])[1][0]
    return [
        ("Monte Carlo", "samples per point", m["samples"], "-", "MC standard error well below the effects measured"),
        ("Monte Carlo", "block size", m["block_size"], "samples", "seeding unit; bounds memory"),
        ("Monte Carlo", "shards per scenario", m["shards"], "-", "parallelism only; results do not depend on it"),
        ("Monte Carlo", "jackknife groups", m["groups"], "-", "MC uncertainty of every metric"),
        ("Monte Carlo", "estimator", m["estimator"], "-",
         "control_variate: antithetic pairs and the second-order Taylor polynomial as a control variate, far more "
         "precise per CPU second away from the trust boundary (benchmarks/README.md); each point falls back to plain "
         "where that is more precise, and non-rectified geometries use plain"),
        ("UT", "alpha", ut["alpha"], "-", f"Julier (2002) scaled UT; with n = 4 this gives W_m0 = lambda/(n+lambda) "
         f"= {wm0:.4g}"),
        ("UT", "beta", ut["beta"], "-", "beta = 2 is optimal for Gaussian priors" if ut["beta"] == 2
         else "beta = 2 would be optimal for Gaussian priors"),
        ("UT", "kappa", ut["kappa"], "-", f"n + kappa = {4 + ut['kappa']:g}"),
    ]


def _metrics_rows(config: dict) -> list:
    level = config["metrics"]["coverage_level"]
    h_max, kl_max = config["metrics"]["trust_hellinger_max"], config["metrics"]["trust_kl_max"]
    return [
        ("metrics", "coverage level", level, "-", f"{100 * level:g} % ellipsoid"),
        ("metrics", "coverage samples", config["metrics"]["coverage_samples"], "-", "first blocks of the MC run"),
        ("metrics", "trust: min coverage", config["metrics"]["trust_coverage_min"], "-", "chosen threshold"),
        ("metrics", "trust: max Hellinger distance to the exact distribution", h_max,
         "-", "a moment-free divergence that exists at every point; for nearly Gaussian pairs H^2 is about KL / 4, "
         f"so H = {h_max:g} corresponds to a KL of about {4 * h_max ** 2:.2g} nats"),
        ("metrics", "reported: max KL(MC || method)", kl_max, "nats",
         "moment criterion on the declared estimand; reported, not used for trust"),
    ]


def _calibration_rows(config: dict) -> list:
    rows = []
    cs = config.get("calibration_study", {})
    if cs:
        rows += [
            ("calibration", "focal length, principal point (1 sigma)",
             f"{cs.get('sigma_focal_px', 0.5):g}, {cs.get('sigma_cx_px', 0.5):g}, {cs.get('sigma_cy_px', 0.5):g}",
             "px", "of the order of the parameter standard deviations a stereo calibration (e.g. OpenCV "
             "stereoCalibrate's stdDeviations) reports for a well-observed rig; the share and per-rig studies"),
            ("calibration", "baseline (1 sigma)", cs.get("sigma_baseline_m", 0.0005), "m",
             "a fraction of a millimetre, as calibration reports for a rigid rig"),
            ("calibration", "relative yaw, pitch (1 sigma)",
             f"{cs.get('sigma_yaw_deg', 0.005):g}, {cs.get('sigma_pitch_deg', 0.005):g}", "deg",
             "what is left after rectification; yaw is a disparity offset of about f tan(psi)"),
            ("calibration", "rigs of the per-rig study", cs.get("rigs", 200), "-",
             "each draws its calibration error once and keeps it for every point and sample"),
        ]
    base = CalibrationSigmas.from_mapping(config.get("noise", {}).get("calibration", {}))
    rows.append(("calibration", "drawn by the Monte Carlo (noise.calibration)", base.describe(), "-",
                 "none: the chapter's footnote 1, an exactly known rig" if not base.any else
                 "every scenario draws a rig for every sample"))
    for name, sc in config.get("scenarios", {}).items():
        if sc.get("calibration"):
            own = CalibrationSigmas.from_mapping(scenario_calibration(config, name))
            rows.append(("calibration", f"drawn in scenario {name}", own.describe(), "-",
                         "the ensemble view: a rig for every sample, every method on (pixels, parameters)"))
    return rows


def _curves_and_realdata_rows(config: dict) -> list:
    rows = []
    rc = config.get("regime_curves", {})
    if rc:
        rows.append(("shipped curves", "uL-uR correlations tabulated",
                     ", ".join(f"{c:g}" for c in rc.get("corr_u", [0.0])), "-",
                     "the range of users' matchers; interpolated between, a sweep outside"))
        if rc.get("noise_models"):
            rows.append(("shipped curves", "noise models tabulated",
                         "; ".join(describe_spec(m) for m in rc["noise_models"]), "-",
                         "the heavy-tailed models of the noise-model sweeps, besides the Gaussian"))
    rd = config.get("realdata", {})
    if rd.get("enabled", True):
        rows += [
            ("real data", "stereo pair", rd.get("dataset", "skimage_motorcycle"), "-",
             "Middlebury 2014 motorcycle with sub-pixel ground truth (as scikit-image ships it, calibration from its "
             "docstring); it tests the noise model, not this rig"),
            ("real data", "scales", ", ".join(f"1/{k}" for k in rd.get("scales", [1, 2, 4])), "-",
             "the pair down-sampled: how the errors change with resolution"),
            ("real data", "matcher: window, features", f"{rd.get('window_px', 11)} px, {rd.get('max_features', 1500)}",
             "-", "a plain sparse NCC matcher with a parabola peak (stands for a user's matcher)"),
            ("real data", "rejection: NCC, peak ratio, left-right",
             f"{rd.get('ncc_min', 0.8):g}, {rd.get('peak_ratio_max', 0.9):g}, {rd.get('lr_max_px', 1.0):g} px", "-",
             "common defaults of such matchers"),
        ]
    return rows


def _scenario_rows(config: dict) -> list:
    n = config["noise"]
    rows = []
    for name, sc in config["scenarios"].items():
        v = sc["values"]
        desc = (f"{v['start']:g} to {v['stop']:g}, {v['num']} {v.get('spacing', 'linear')}" if isinstance(v, dict)
                else ", ".join(f"{x:g}" for x in v))
        extra = ", ".join(f"{k} = {x:g}" for k, x in sc.get("set", {}).items())
        if "samples" in sc:
            extra = (extra + ", " if extra else "") + f"{sc['samples']} MC samples per point"
        why = (extra + "; " if extra else "") + sc.get("geometry", DEFAULT_GEOMETRY)
        if "noise_model" in sc:
            why += f"; {describe_spec({**n, **sc['noise_model']})} pixel noise"
        rows.append((f"scenario {name}", f"sweep of {sc['sweep']}", desc, "-", why))
    return rows
