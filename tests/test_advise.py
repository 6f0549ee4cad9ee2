import subprocess
import sys

import pytest

from stereo_uq.advise import advise, main


def test_advise_thresholds_are_consistent_with_a_boundary_check():
    df = advise(718.9, 0.54, 0.5, methods=["linearised", "unscented"], samples=8 * 8192).set_index("method")
    # the UT is trusted at least as far as linearisation
    assert df.loc["unscented", "max_depth_m"] >= df.loc["linearised", "max_depth_m"]
    lin = df.loc["linearised"]
    assert lin["status"] in ("crossed", "limited by unstable MC moments") and 20 < lin["max_depth_m"] < 300
    # an independent MC run at the boundary sits near the limit of the binding criterion
    if lin["binding_criterion"] == "coverage":
        assert abs(lin["check_coverage"] - 0.9) < 0.03
    else:
        assert 0.01 < lin["check_kl_nats"] < 0.25
    # larger noise -> shorter trusted range, by about the noise ratio (the threshold lives in d / sigma_d)
    noisy = advise(718.9, 0.54, 1.0, methods=["linearised"], samples=8 * 8192).iloc[0]
    assert noisy["max_depth_m"] == pytest.approx(lin["max_depth_m"] / 2, rel=0.25)


@pytest.mark.parametrize("args,needle", [
    (["--focal-px", "-5", "--baseline-m", "0.5", "--sigma-px", "0.5"], "--focal-px"),
    (["--focal-px", "700", "--baseline-m", "0", "--sigma-px", "0.5"], "--baseline-m"),
    (["--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "nan"], "--sigma-px"),
    (["--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "0.5", "--corr-u", "1"], "--corr-u"),
    (["--focal-px", "700", "--baseline-m", "0.5", "--sigma-px", "0.5", "--methods", "magic"], "unknown method"),
])
def test_impossible_inputs_exit_non_zero(capsys, args, needle):
    assert main(["advise", *args]) == 2
    assert needle in capsys.readouterr().err


def test_module_entry_point():
    out = subprocess.run([sys.executable, "-m", "stereo_uq", "advise", "--focal-px", "718.9", "--baseline-m", "0.54",
                          "--sigma-px", "0.5", "--methods", "unscented", "--samples", "65536"],
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "unscented" in out.stdout and "boundary check" in out.stdout
