"""The chapter's tables and key numbers, against hand computations on small inputs."""

import numpy as np
import pandas as pd
import pytest
import yaml
from workflow_helpers import ROOT

from stereo_uq.report.chapter import key_numbers, render_caption, rst_to_latex
from stereo_uq.report.setuptable import setup_table
from stereo_uq.report.tables import DEPTH_BANDS, accuracy_summary


def _metrics():
    rows = []
    for i, (z, r) in enumerate([(2.0, 273.0), (30.0, 18.2), (40.0, 13.6), (160.0, 3.4)]):
        for m, e in (("linearised", -0.01 * i), ("unscented", 0.001 * i)):
            rows.append({"scenario": "depth", "point_id": i, "method": m, "variant": "default", "z_true_m": z,
                         "d_over_sigma_d": r, "rel_mean_err_z": e, "rel_mean_err_z_se": 0.001, "std_ratio_z": 1 - 0.01 * i,
                         "std_ratio_z_se": 0.002, "kl_mc_method_nats": 0.01 * i, "kl_mc_method_nats_se": 0.001,
                         "hellinger_exact": 0.02 * (i + 1), "hellinger_exact_se": 0.003 * (i + 1),
                         "coverage": 0.95 - 0.01 * i, "coverage_se": 0.001, "moments_unstable": False,
                         "mc_mean_z_m": z * (1 + 1 / r**2),
                         "mc_mean_z_se_m": z * 1e-4, "hellinger_exact_mc_gaussian": 0.01 * (i + 1)})
    return pd.DataFrame(rows)


def test_accuracy_summary_band_means_and_standard_errors():
    out = accuracy_summary(_metrics())
    band = out[(out["band_low"] == 8.0) & (out["method"] == "Linearisation (EKF)")].iloc[0]
    assert band["points"] == 2 and (band["depth_min_m"], band["depth_max_m"]) == (30.0, 40.0)
    assert band["depth_err_pct"] == pytest.approx(100 * (-0.01 - 0.02) / 2)
    assert band["depth_err_pct_se"] == pytest.approx(100 * np.sqrt(2 * 0.001**2) / 2)  # independent points
    assert band["hellinger"] == pytest.approx((0.04 + 0.06) / 2)
    assert set(out["band_low"]) <= {lo for lo, _ in DEPTH_BANDS}


def test_key_numbers_come_from_the_tables():
    thr = pd.DataFrame([
        {"method": "linearised", "criterion": "verdict", "threshold": 11.5, "depth_m": 47.5, "depth_low_m": 48.2,
         "depth_high_m": 46.8, "status": "crossed"},
        {"method": "inverse_depth", "criterion": "verdict", "threshold": 3.41, "depth_m": 160.0, "depth_low_m": 160.0,
         "depth_high_m": 160.0, "status": "trusted over the whole range"},
    ])
    mc = pd.DataFrame({"rejected_fraction": [0.0, 0.0012], "moments_unstable": [False, False]})
    settings = dict(focal_px=718.856, baseline_m=0.5372, sigma_px=0.5, samples=10**7, coverage_level=0.95,
                    coverage_min=0.9, kl_max=0.05, hellinger_max=0.1, d_min_px=0.25)
    k = key_numbers(thr, _metrics(), mc, settings)
    assert k["SUQLinVerdictDsd"] == "11.5" and k["SUQLinVerdictDepthM"] == "47.5"
    assert k["SUQLinVerdictDepthRangeM"] == "46.8--48.2" and k["SUQInverseDepthVerdictDepthM"] == "beyond 160"
    assert k["SUQZMaxM"] == "1545" and k["SUQMaxRejectedFraction"] == "0.0012"
    assert k["SUQFloorHellingerFar"] == "0.04" and k["SUQFarDsd"] == "3.4"
    assert k["SUQSibleyRatio"].startswith("1.000(")  # the synthetic MC bias is exactly Z sigma_d^2 / d^2


def test_setup_table_lists_every_assumption_of_the_config():
    cfg = yaml.safe_load((ROOT / "config" / "config.yaml").read_text())
    df = setup_table(cfg)
    assert set(cfg["scenarios"]) == {g.removeprefix("scenario ") for g in df["group"] if g.startswith("scenario ")}
    values = dict(zip(df["parameter"], df["value"]))
    assert values["smallest valid disparity d_min"] == str(cfg["estimand"]["d_min_px"])
    assert values["estimator"] == cfg["montecarlo"]["estimator"] and (df["why (assumption)"].str.len() > 5).all()


def test_captions_render_to_latex_with_config_values():
    rst = (ROOT / "workflow/report/coverage_vs_depth.rst").read_text()
    cfg = yaml.safe_load((ROOT / "config" / "ci.yaml").read_text())
    cfg.setdefault("metrics", {}).update(coverage_level=0.95, trust_coverage_min=0.9)
    tex = rst_to_latex(render_caption(rst, cfg))
    assert "95 \\% ellipsoid" in tex and "$(X/Z, Y/Z, 1/Z)$" in tex and "{{" not in tex


def test_the_invariance_caption_states_the_bounds_the_lookup_uses():
    """The caption of table regime_invariance names the calibration bounds its every-bound row measures: the ones
    stereo_uq.trust.curves.CALIBRATION_BOUNDS holds (the pitch's moved from 0.25 to 1 deg, issue 36)."""
    from stereo_uq.trust.curves import CALIBRATION_BOUNDS as B

    cfg = yaml.safe_load((ROOT / "config" / "ci.yaml").read_text())
    text = rst_to_latex(render_caption((ROOT / "workflow/report/table_regime_invariance.rst").read_text(), cfg))
    assert f"the pitch {B['sigma_pitch_deg']:g} deg" in text, text
    assert f"$\\sigma_{{c_x}}$ {B['sigma_cx/sigma_d']:g}" in text and f"{B['sigma_cy/sigma_d']:g} $\\sigma_d$" in text


def test_the_invariance_and_one_rig_sentences_say_the_tables_numbers():
    import pandas as pd

    from stereo_uq.report.chapter import invariance_sentence, rigs_sentence

    rows = []
    for q, v, t, shift in (("sigma_v/sigma_u", 2.0, "exact", 1e-13), ("corr_v", 0.9, "exact (in distribution)", 0.012),
                           ("d_min/sigma_d", 1.0, "bounded", 0.031), ("seed", float("nan"), "Monte Carlo floor", 0.045),
                           ("corr_u", 0.9, "tabulated", 0.087)):
        for m in ("linearised", "unscented", "inverse_depth"):
            rows.append({"quantity": q, "value": v, "treatment": t, "method": m, "criterion": "coverage",
                         "limit": 0.9, "k_base": 5.0, "k": 5.0 * (1 + shift), "shift_rel": shift if m != "linearised"
                         else shift / 2, "interval_rel": 0.02})
    text = invariance_sentence(pd.DataFrame(rows))
    assert "move by less than 0.001~\\%" in text and "(measured: 1.2~\\%)" in text
    assert "Cartesian methods' thresholds move by at most 3.1~\\% and the inverse-depth Gaussian's by 3.1~\\%" in text
    assert ("$\\rho_u = 0.9$ leaves the thresholds of linearisation exactly where they are" in text
            and "at most 4.3~\\%, are Monte Carlo error" in text and "the unscented transform by at most 8.7~\\%" in text)
    assert "differ by up to 4.5~\\%" in text
    summ = pd.DataFrame([{"sigma_choice": "matcher", "sigma_px": 0.15, "depth_m": z, "rigs": 50,
                          "abs_error_over_sigma_median": e, "abs_error_over_sigma_median_lo": e - 0.1,
                          "abs_error_over_sigma_median_hi": e + 0.1, "abs_error_over_sigma_q95": 2 * e,
                          "abs_error_over_sigma_q95_lo": 2 * e - 0.2, "abs_error_over_sigma_q95_hi": 2 * e + 0.3,
                          "coverage_ensemble_mean": 0.95, "coverage_ensemble_mean_se": 0.01,
                          "coverage_ensemble_q05": 0.8, "coverage_ensemble_q95": 0.99,
                          "coverage_pixel_mean": 0.3, "coverage_pixel_mean_se": 0.02, "coverage_pixel_q05": 0.0,
                          "coverage_pixel_q95": 0.8, "interval_coverage_pixel_mean": 0.9,
                          "interval_coverage_pixel_mean_se": 0.01} for z, e in ((5.0, 0.45), (80.0, 0.23))])
    text = rigs_sentence(summ)
    assert "(50 rigs from the same sigmas; brackets: 95~\\% intervals" in text
    assert "a sub-pixel matcher with $\\sigma = 0.150$~px)" in text
    assert ("at 5.00~m the median rig's systematic depth error is 0.45~[0.35, 0.55]~$\\sigma_Z$ and 5~\\% of rigs "
            "exceed 0.90~[0.70, 1.2]") in text
    assert "misses mostly sideways" in text


def test_the_corr_u_clause_reports_a_proved_zero_as_zero_and_the_shift_at_the_default_limits():
    """Issue 28, item 7: linearisation's and second order's shift under rho_u is zero by proof (the measured
    one is Monte Carlo error); the sigma-point methods' shift at the default limits apart from near failure."""
    import pandas as pd

    from stereo_uq.report.chapter import invariance_sentence

    rows = []
    for method, at_default, near_failure in (("linearised", 0.010, 0.003), ("second_order", -0.008, 0.001),
                                             ("unscented", 0.006, 0.089), ("cubature", 0.004, 0.088),
                                             ("gauss_hermite", -0.008, -0.049)):
        for crit, lim, shift in (("hellinger", 0.1, at_default), ("hellinger", 0.3, near_failure),
                                 ("coverage", 0.9, float("nan"))):
            rows.append(dict(quantity="corr_u", treatment="tabulated", method=method, criterion=crit, value=0.9,
                             limit=lim, k_base=10.0, k=10.0 * (1 + shift), shift_rel=shift, interval_rel=0.016))
    text = invariance_sentence(pd.DataFrame(rows))
    assert "leaves the thresholds of linearisation and second order exactly where they are" in text
    assert "at most 1.0~\\%, are Monte Carlo error" in text
    assert "the unscented transform, cubature and Gauss-Hermite by at most 0.8~\\% at the default limits" in text
    assert "up to 8.9~\\% at the loosest Hellinger limit 0.3, near their failure" in text
