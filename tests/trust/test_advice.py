import subprocess
import sys

import numpy as np
import pytest
from testdata import KITTI

from stereo_uq.cli.main import main
from stereo_uq.propagation.registry import METHODS
from stereo_uq.trust.advice import advise, looked_up


@pytest.mark.parametrize("rig", [dict(focal_px=KITTI["focal_px"], baseline_m=KITTI["baseline_m"], sigma_px=0.5),
                                 dict(focal_px=1400.0, baseline_m=0.12, sigma_px=0.3)])
def test_every_verdict_agrees_with_its_independent_boundary_check(rig):
    df, thr = advise(**rig)
    assert list(df["method"]) == list(METHODS)
    assert df["check_consistent"].all(), df[["method", "status", "check_note"]].to_string()
    assert not thr["status"].str.contains("unstable").any()
    d = df.set_index("method")
    # the inverse-depth Gaussian is exact for a rectified rig: trusted over the whole range
    assert d.loc["inverse_depth", "status"] == "trusted over the whole range"
    lin = d.loc["linearised"]
    assert lin["status"] == "crossed" and lin["max_depth_low_m"] < lin["max_depth_m"] < lin["max_depth_high_m"]


def test_thresholds_live_in_d_over_sigma_d():
    """Twice the noise halves the trusted depth: the threshold is a d / sigma_d."""
    a, _ = advise(718.9, 0.54, 0.5, methods=["linearised"], samples=8 * 8192)
    b, _ = advise(718.9, 0.54, 1.0, methods=["linearised"], samples=8 * 8192)
    assert b["max_depth_m"].iloc[0] == pytest.approx(a["max_depth_m"].iloc[0] / 2, rel=0.15)


@pytest.mark.parametrize("args,needle", [
    (["--focal-px", "-5", "--baseline-m", "0.5", "--sigma-px", "0.5"], "--focal-px"),
    (["--focal-px", "700", "--baseline-m", "0", "--sigma-px", "0.5"], "--baseline-m"),
    (["--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "nan"], "--sigma-px"),
    (["--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "0.5", "--corr-u", "1"], "--corr-u"),
    (["--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "0.5", "--methods", "magic"], "unknown method"),
    (["--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "0.5", "--d-min-px", "0"], "--d-min-px"),
])
def test_impossible_inputs_exit_non_zero(capsys, args, needle):
    assert main(["advise", *args]) == 2
    assert needle in capsys.readouterr().err


def test_module_entry_point_and_help():
    out = subprocess.run([sys.executable, "-m", "stereo_uq", "advise", "--focal-px", "718.9", "--baseline-m", "0.54",
                          "--sigma-px", "0.5", "--methods", "unscented", "inverse_depth", "--samples", "65536",
                          "--verify"], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "unscented" in out.stdout and "check at each method's limit: all agree" in out.stdout
    assert "estimand: matches with disparity d > 0.25 px" in out.stdout and "95 % ellipsoid" in out.stdout
    assert "Z <= f b / (k sigma_d)" in out.stdout and "inverse-depth Gaussian" in out.stdout
    assert all(len(line) < 100 for line in out.stdout.splitlines()) and "(+- 0)" not in out.stdout
    # per-point warnings stay in pipeline logs; the one line allowed says the shipped curves predate this code
    assert all(line.startswith("warning: the shipped curves") for line in out.stderr.splitlines()), out.stderr
    helptext = subprocess.run([sys.executable, "-m", "stereo_uq", "advise", "--help"], capture_output=True, text=True,
                              timeout=60).stdout
    assert "Hellinger" in helptext and "covers at least" in helptext and "--d-min-px" in helptext
    assert "95 % ellipsoid" in helptext and "%%" not in helptext


@pytest.mark.parametrize("value", ["0", "1", "1.2", "-0.1", "lots"])
def test_limits_outside_zero_one_are_refused(capsys, value):
    with pytest.raises(SystemExit) as exc:
        main(["advise", "--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "0.5", "--coverage-min", value])
    assert exc.value.code == 2 and "--coverage-min must" in capsys.readouterr().err


def test_the_report_states_the_rule_and_the_whole_range_without_a_zero_tolerance():
    import pandas as pd

    from stereo_uq.cli.advise_report import report_lines

    df = pd.DataFrame([
        dict(method="linearised", status="crossed", d_over_sigma_d_min=11.6, max_depth_m=47.4, max_depth_low_m=44.3,
             max_depth_high_m=49.6, binding_criterion="hellinger", check_consistent=True, check_kl_nats=0.006,
             check_note="hellinger 0.102 at its limit 0.1 (+- 0.011)"),
        dict(method="inverse_depth", status="trusted over the whole range", d_over_sigma_d_min=3.0, max_depth_m=183.0,
             max_depth_low_m=183.0, max_depth_high_m=183.0, binding_criterion="coverage", check_consistent=True,
             check_kl_nats=0.0003, check_note="coverage 0.953 within its limit 0.9"),
    ])
    lines = report_lines(df, 718.9, 0.54, 0.5, 0.707, 0.25, 0.9, 0.1)
    text = "\n".join(lines)
    assert all(len(line) < 100 for line in lines)
    row = next(line for line in lines if line.strip().startswith("linearised"))
    # k and its interval are the depths' d / sigma_d: f b / (Z sigma_d)
    k_lo, k_hi = 718.9 * 0.54 / (49.6 * 0.707), 718.9 * 0.54 / (44.3 * 0.707)
    assert f"11.6 [{k_lo:.3g}, {k_hi:.3g}]" in row and "hellinger" in row
    assert "trusted over the whole range tested: to Z = 183 m (d/sigma_d = 3)" in text
    assert "range tested stops at d/sigma_d = 3" in text


def test_the_default_answer_is_looked_up_and_agrees_with_the_sweep():
    from stereo_uq.trust.advice import looked_up

    quick, _, _ = looked_up(718.9, 0.54, 0.5, ["linearised", "inverse_depth"], 0.9, 0.1)
    swept, _ = advise(718.9, 0.54, 0.5, methods=["linearised", "inverse_depth"], samples=131072)
    q, s_ = quick.set_index("method"), swept.set_index("method")
    for m in ("linearised",):  # the sweep's and the curves' intervals overlap
        assert q.loc[m, "max_depth_low_m"] <= s_.loc[m, "max_depth_high_m"]
        assert s_.loc[m, "max_depth_low_m"] <= q.loc[m, "max_depth_high_m"]
    assert q.loc["inverse_depth", "status"] == s_.loc["inverse_depth", "status"] == "trusted over the whole range"
    out = subprocess.run([sys.executable, "-m", "stereo_uq", "advise", "--focal-px", "718.9", "--baseline-m", "0.54",
                          "--sigma-px", "0.5", "--corr-u", "0.95", "--methods", "linearised", "--samples", "65536"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "outside the shipped curves (corr_u = 0.95: the curves of gaussian hold" in out.stdout


def test_a_correlated_noise_is_looked_up_and_agrees_with_the_sweep():
    quick, _, _ = looked_up(718.9, 0.54, 0.5, ["linearised", "unscented"], 0.9, 0.1, corr_u=0.5)
    swept, _ = advise(718.9, 0.54, 0.5, 0.5, methods=["linearised", "unscented"], samples=131072)
    q, s_ = quick.set_index("method"), swept.set_index("method")
    for m in ("linearised", "unscented"):  # the intervals overlap
        assert q.loc[m, "max_depth_low_m"] <= s_.loc[m, "max_depth_high_m"], m
        assert s_.loc[m, "max_depth_low_m"] <= q.loc[m, "max_depth_high_m"], m


def test_a_noise_model_of_the_table_is_looked_up(capsys):
    assert main(["advise", "--focal-px", "718.9", "--baseline-m", "0.54", "--sigma-px", "0.5", "--noise-model",
                 "student_t", "--dof", "3", "--methods", "linearised"]) == 0
    out = capsys.readouterr().out
    assert "Student-t, 3 dof of scale 0.5 px" in out and "looked up in the curves" in out


def test_any_tabulated_coverage_level_is_looked_up(capsys):
    assert main(["advise", "--focal-px", "718.9", "--baseline-m", "0.54", "--sigma-px", "0.5", "--coverage-level",
                 "0.68", "--coverage-min", "0.6", "--methods", "linearised"]) == 0
    out = capsys.readouterr().out
    assert "68 % ellipsoid" in out and "looked up in the curves" in out


@pytest.mark.parametrize("model", ["student_t", "contaminated"])
def test_heavy_tailed_noise_calls_nothing_exact_and_says_what_to_do(capsys, model):
    """Issue 28, item 2: under heavy-tailed noise no Gaussian is exact, the inverse-depth one included."""
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5", "--noise-model",
                 model]) == 0
    out = capsys.readouterr().out
    assert "exact for a rectified rig" not in out and "no Gaussian is exact" in out
    assert "screen" in out and "inflate sigma" in out
    assert max(len(line) for line in out.splitlines()) < 100
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5"]) == 0
    assert "exact for a rectified rig under" in capsys.readouterr().out  # Gaussian noise: it is exact


def test_sigma_px_is_the_scale_and_the_dof_default_is_one(capsys):
    """Issue 28, item 3: one meaning of sigma_px (the model's scale) and one default dof everywhere."""
    import yaml

    from stereo_uq.cli.main import build_parser
    from stereo_uq.geometry.noise import NoiseModel
    from testdata import ROOT

    schema = yaml.safe_load((ROOT / "workflow" / "schemas" / "config.schema.yaml").read_text())
    noise = schema["properties"]["noise"]["properties"]
    assert noise["sigma_px"]["description"].startswith("Scale")
    args = build_parser().parse_args(["advise", "--focal-px", "1", "--baseline-m", "1", "--sigma-px", "1"])
    assert noise["dof"]["default"] == NoiseModel().dof == args.dof == 3.0
    helps = {a.dest: a.help for a in build_parser()._subparsers._group_actions[0].choices["advise"]._actions}
    assert "scale" in helps["sigma_px"] and "standard deviation" in helps["sigma_px"]
    # a Gaussian sigma measured from the matches is not a heavy-tailed model's scale: refused with the reason
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-from", "skimage_motorcycle",
                 "--noise-model", "contaminated"]) == 2
    assert "--sigma-from measures a Gaussian sigma" in capsys.readouterr().err


def test_a_dof_outside_the_table_takes_a_sweep_under_that_model(capsys):
    """Issue 28, item 3: --dof 5 falls back to a quick sweep of Student-t noise, saying so."""
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5", "--noise-model",
                 "student_t", "--dof", "5", "--methods", "linearised", "--samples", "131072"]) == 0
    out = capsys.readouterr().out
    assert "outside the shipped curves (noise model student_t:dof=5" in out and "Student-t, 5 dof" in out
    assert "linearised" in out


def _row(coverage, coverage_se, hellinger, hellinger_se):
    import pandas as pd

    return pd.Series({"coverage": coverage, "coverage_se": coverage_se, "hellinger_exact": hellinger,
                      "hellinger_exact_se": hellinger_se, "kl_mc_method_nats": 0.0, "kl_mc_method_nats_se": 0.0,
                      "method_valid": True})


def test_verify_compares_like_with_like():
    """Issue 28, item 4: trusted nowhere, the check agrees when the binding criterion fails (whatever the
    other one shows); an exact tie (no Monte Carlo error) agrees; a binding criterion that passes disagrees."""
    from stereo_uq.evaluation.thresholds import CROSSED, NOWHERE
    from stereo_uq.trust.advice import _check

    limits = {"coverage": 0.9, "hellinger": 0.005, "kl": 0.05}
    ok, note = _check(_row(0.95, 0.0005, 0.0209, 0.0015), limits, "hellinger", NOWHERE)
    assert ok and "coverage 0.95 within its limit 0.9" in note and "(not binding)" in note
    ok, note = _check(_row(0.95, 0.0005, 0.004, 0.0001), limits, "hellinger", NOWHERE)
    assert not ok and "passes its limit" in note
    tie = 0.1 * 0.05  # a closed-form value equal to the limit up to rounding
    assert _check(_row(0.95, 0.0005, tie, 0.0), limits, "hellinger", CROSSED)[0]
    assert not _check(_row(0.95, 0.0005, 0.006, 0.0), limits, "hellinger", CROSSED)[0]


def test_an_unreachable_coverage_limit_is_refused(capsys):
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5", "--coverage-level",
                 "0.7"]) == 2
    assert "--coverage-min 0.9 exceeds --coverage-level 0.7" in capsys.readouterr().err
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5", "--coverage-level",
                 "0.68", "--coverage-min", "0.6"]) == 0


def test_verify_checks_the_looked_up_answer_on_this_rig():
    """`advise --verify` checks the lookup itself (one Monte Carlo point per method at its looked-up boundary):
    the depths are the lookup's, and on a rig the curves were not measured on every check agrees (the lookup's
    invariance in d / sigma_d)."""
    from stereo_uq.trust.verify import verify_lookup

    rig = dict(focal_px=1400.0, baseline_m=0.3, sigma_px=0.5)
    df, _ = verify_lookup(**rig, methods=None, coverage_min=0.9, hellinger_max=0.1)
    look, _, _ = looked_up(**rig, methods=list(df["method"]), coverage_min=0.9, hellinger_max=0.1)
    np.testing.assert_allclose(df["max_depth_m"], look["max_depth_m"], rtol=1e-12)
    assert df["check_consistent"].all(), df[["method", "check_note"]].to_string()


def test_a_method_that_becomes_undefined_is_not_said_to_be_limited_by_a_criterion():
    """Issue 28, item 5: where the first failing point is one where the method is undefined, the report says
    so instead of naming the criterion."""
    from stereo_uq.cli.advise_report import report_lines
    from stereo_uq.geometry.noise import NoiseModel
    from stereo_uq.propagation.registry import METHODS

    noise = NoiseModel.from_key("contaminated:fraction=0.1,scale=10")
    df, _, _ = looked_up(1400, 0.3, 0.5, list(METHODS), 0.9, 0.9999, 0.95, 0.0, noise.key)
    lines = report_lines(df, 1400, 0.3, 0.5, 0.707, 0.25, 0.9, 0.9999, noise=noise)
    ut = next(line for line in lines if line.strip().startswith("unscented"))
    assert "undefined beyond" in ut and not ut.rstrip().endswith("hellinger")


def test_a_calibrated_verdict_keeps_both_criteria_and_shows_pixel_noise_alone(capsys):
    """Issue 28, item 1: with a calibration sigma the verdict keeps both criteria (the Hellinger distance to the
    ensemble's mixture density), and the output shows the pixel-only answer under the same criteria beside it;
    a 0.005 deg yaw (0.12 px of disparity against 0.71 px) leaves linearisation's depth within 10 % of pixel
    noise alone (it was 114 m against 51 m when the calibrated verdict judged by coverage alone)."""
    assert main(["advise", "--focal-px", "1400", "--baseline-m", "0.3", "--sigma-px", "0.5", "--sigma-yaw-deg",
                 "0.005", "--methods", "linearised", "--samples", "131072"]) == 0
    out = capsys.readouterr().out
    assert "to compare like with like" in out and "coverage alone" not in out
    assert "its Hellinger distance to the exact distribution is at most 0.1" in out
    verdict = next(line for line in out.splitlines() if line.strip().startswith("linearised") and "[" in line)
    assert verdict.rstrip().endswith("hellinger")
    row = next(line for line in out.splitlines() if line.strip().startswith("linearised") and line.count(" m") == 2)
    calibrated, alone = (float(v) for v in row.replace(" m", "").split()[1:3])
    assert abs(calibrated / alone - 1) < 0.1 and 40 < alone < 60


def test_a_method_with_no_gaussian_on_the_input_is_undefined_not_untrusted():
    """Four rig parameters make Gauss-Hermite's input 8-dimensional: 5**8 nodes, more than the propagator
    accepts, so it has no Gaussian at any point. advise says so, gives it no depth and does not count its
    missing check as a disagreement (it printed "not trusted even at 9.15 m" and "DISAGREES" with NaNs)."""
    from stereo_uq.cli.advise_report import report_lines
    from stereo_uq.evaluation.thresholds import UNDEFINED
    from stereo_uq.propagation.calibrated import CalibrationSigmas
    from stereo_uq.propagation.propagators import gauss_hermite

    with pytest.raises(ValueError, match="too many"):  # the propagator's own refusal, independent of advise
        gauss_hermite(lambda x: x[..., :3], np.zeros(8), np.eye(8))
    cal = CalibrationSigmas(sigma_focal_px=1.0, sigma_baseline_m=0.0005, sigma_cx_px=0.3, sigma_yaw_deg=0.005)
    df, thr = advise(718.9, 0.54, 0.5, methods=["gauss_hermite", "linearised"], samples=65536, n_ratios=4,
                     calibration=cal)
    gh, lin = df.set_index("method").loc["gauss_hermite"], df.set_index("method").loc["linearised"]
    assert (thr.loc[thr["method"] == "gauss_hermite", "status"] == UNDEFINED).all()
    assert np.isnan(gh["max_depth_m"]) and gh["check_consistent"] is None
    assert lin["status"] != UNDEFINED and lin["check_consistent"] and 30 < lin["max_depth_m"] < 70
    out = "\n".join(report_lines(df, 718.9, 0.54, 0.5, 0.5 * np.sqrt(2), 0.25, 0.9, 0.1, 0.95, cal))
    assert "gauss_hermite  undefined: no Gaussian on this input (n = 8: 4 pixels, 4 rig parameters)" in out
    assert "all agree (1 not checked: undefined)" in out and "DISAGREES" not in out and "not trusted" not in out


def test_too_few_samples_for_verify_name_the_flag_that_exists(capsys):
    """Issue 36, item 5: --samples 100 --verify named a block size no flag sets."""
    from stereo_uq.cli.main import main

    assert main(["advise", "--focal-px", "718.9", "--baseline-m", "0.54", "--sigma-px", "0.5", "--samples", "100",
                 "--verify"]) == 2
    err = capsys.readouterr().err
    assert "error: --samples must be at least 65536" in err and "block" not in err.split("error:")[1].split("(")[0]


def test_sub_pixel_sigmas_sweep_where_the_estimand_keeps_the_points():
    """Issue 36, item 4 (part): at 0.02 px, d_min / sigma_d = 8.8, and the sweep's far points had one accepted
    sample ("need at least 2 for a covariance"). The sweep now starts ESTIMAND_MARGIN sigma_d above the cut, and
    is unchanged wherever d_min / sigma_d <= 1 (the shipped curves' domain)."""
    from stereo_uq.geometry.estimand import sigma_disparity_px
    from stereo_uq.trust.sweeps import ESTIMAND_MARGIN, sweep_ratios

    np.testing.assert_array_equal(sweep_ratios((60.0, 3.0), 24, sigma_disparity_px(0.5)), np.geomspace(60, 3, 24))
    sd = sigma_disparity_px(0.02)
    r = sweep_ratios((60.0, 3.0), 8, sd)
    assert r[-1] == pytest.approx(0.25 / sd + ESTIMAND_MARGIN) and r[0] == 60.0
    assert sweep_ratios((60.0, 3.0), 8, sigma_disparity_px(1e-4))[0] > 60  # the range moves up with the floor
    verdict, thr = advise(1400.0, 0.12, 0.02, methods=["linearised", "unscented"], samples=65536, n_ratios=8)
    assert np.isfinite(verdict["max_depth_m"]).all() and (verdict["max_depth_m"] < 1400 * 0.12 / 0.25).all()
    assert (thr["range_min"] >= 0.25 / sd + ESTIMAND_MARGIN - 1e-9).all()


def test_the_calibrated_text_says_what_was_done(capsys):
    """Issue 36, item 5 (part): the --sigma-* help does not promise a sweep where a lookup answers; a yaw-less
    query does not claim the Monte Carlo drew the yaw; the footer does not call inverse depth exact under
    calibration."""
    from stereo_uq.cli.main import build_parser, main

    helptext = build_parser()._subparsers._group_actions[0].choices["advise"].format_help()
    assert "looked up in the calibrated curves within their bounds" in " ".join(helptext.split())
    flags = ["advise", "--focal-px", "718.856", "--baseline-m", "0.5372", "--sigma-px", "0.5"]
    assert main(flags + ["--sigma-focal-px", "0.7"]) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "drew the yaw" not in out and "drew the focal length" in out  # a scale ratio of 0.00097, interpolated
    assert "each Monte Carlo sample's point is triangulated by its own drawn rig" in out
    assert "with calibration uncertainty linearised in the rig's parameters" in out
    assert main(flags + ["--sigma-yaw-deg", "0.005"]) == 0
    assert "their Monte Carlo drew the yaw for every sample" in " ".join(capsys.readouterr().out.split())
    assert main(flags + ["--sigma-cx-px", "0.1"]) == 0
    assert "no yaw or scale sigma, so these are the pixel-noise curves" in " ".join(capsys.readouterr().out.split())
    assert main(flags) == 0
    out = " ".join(capsys.readouterr().out.split())
    assert "exact for a rectified rig under Gaussian pixel noise" in out and "not exact" not in out


def test_like_with_like_says_what_a_method_trusted_nowhere_reaches():
    """Issue 36: a method not trusted even at the nearest depth tested was listed in the like-with-like table at that
    depth, as if it were its largest trusted depth; it is "< Z" now, "whole range" is ">= Z", and the shares print
    without an exponent."""
    import pandas as pd

    from stereo_uq.cli.advise_report import _percent, _pixel_only_lines
    from stereo_uq.evaluation.thresholds import CROSSED, NOWHERE, WHOLE_RANGE

    df = pd.DataFrame({"method": ["linearised", "inverse_depth"], "status": [NOWHERE, CROSSED],
                       "max_depth_m": [15.17, 24.55]})
    alone = pd.DataFrame({"max_depth_m": [78.64, 303.4], "status": [CROSSED, WHOLE_RANGE]},
                         index=["linearised", "inverse_depth"])
    lines = _pixel_only_lines(df, alone)
    assert lines[2].split() == ["linearised", "<", "15.17", "m", "78.64", "m"]
    assert lines[3].split() == ["inverse_depth", "24.55", "m", ">=", "303.4", "m"]
    assert "nearest depth tested" in lines[-1]
    assert [_percent(x) for x in (0.9999, 0.5, 0.0052)] == ["100 %", "50 %", "0.52 %"]
