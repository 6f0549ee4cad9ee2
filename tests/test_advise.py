import subprocess
import sys

import pytest

from conftest import KITTI
from stereo_uq.advise import advise, main
from stereo_uq.pipeline import METHODS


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
                          "--sigma-px", "0.5", "--methods", "unscented", "inverse_depth", "--samples", "65536"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "unscented" in out.stdout and "boundary check agrees" in out.stdout and "estimand d > 0.25 px" in out.stdout
    assert out.stderr == ""  # per-point warnings stay in pipeline logs
    helptext = subprocess.run([sys.executable, "-m", "stereo_uq", "advise", "--help"], capture_output=True, text=True,
                              timeout=60).stdout
    assert "Hellinger" in helptext and "covers at least" in helptext and "--d-min-px" in helptext
    assert "95 % ellipsoid" in helptext and "%%" not in helptext
