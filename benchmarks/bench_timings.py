"""Every wait the README quotes, measured from fresh processes on this machine, with the machine named.

- the CI config from a fresh clone (``git clone`` of this repository's HEAD into a temporary folder, then
  ``snakemake --cores 2 --configfile config/ci.yaml``; the virtual environment is this one);
- (--full) the full chapter config from a fresh clone, the chapter PDF included;
- the fast tier (``pytest -q -n 2 -m "not workflow"``) and (--suite) the whole suite (``pytest -q -n 2``);
- ``advise`` (the lookup), ``advise --verify``, ``advise --sigma-yaw-deg 0.005`` (the calibrated curves' lookup),
  a realistic focal-length, baseline and yaw sigma (the calibrated curves' scale ratio) against the ensemble sweep
  the same question took before (the ratio printed), a real calibration's six sigmas (cx beyond its bound: the
  twin sets; f and b: both kinds of scale sets) against its ensemble sweep (the ratio printed),
  the same with a focal-length sigma and ``--verify`` (a calibrated Monte Carlo check), and one beyond the
  calibrated curves (``--sigma-yaw-deg 0.1``: an ensemble sweep);
- ``triangulate_with_uncertainty`` on 1e6 points, from a fresh process (imports included), and its first call
  with a calibration sigma (looked up in the calibrated curves).

Targets (issue 29): CI config <= 60 s, full config <= 5 min, fast tier <= 45 s, suite <= 5 min,
advise --verify <= 3 s, a calibrated advise and the first calibrated API call <= 2 s. The README's
"How long things take" quotes this script's output; rerun it after a change that could move a number
there.

Run from the project root: python benchmarks/bench_timings.py [--full] [--suite] [--lookups] (--lookups: only
advise's and the library's rows)
"""

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).parent))
from _common import best_of, machine, timed  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
PY = sys.executable
RIG = ["--focal-px", "718.9", "--baseline-m", "0.54", "--sigma-px", "0.5"]
API = """
import numpy as np
from stereo_uq import RectifiedStereo, triangulate_with_uncertainty
rig = RectifiedStereo(focal_px=718.9, baseline_m=0.54, cx=607.2, cy=185.2)
rng = np.random.default_rng(0)
z = rng.uniform(3, 60, 1_000_000)
u = 607.2 + rng.uniform(-300, 300, z.size)
px = np.column_stack([u, np.full(z.size, 185.2), u - 718.9 * 0.54 / z, np.full(z.size, 185.2)])
r = triangulate_with_uncertainty(px, rig, pixel_sigma=0.25)
assert r.points.shape == (z.size, 3)
"""
API_CALIBRATED = """
import numpy as np
from stereo_uq import RectifiedStereo, triangulate_with_uncertainty
rig = RectifiedStereo(focal_px=718.9, baseline_m=0.54, cx=607.2, cy=185.2)
px = np.array([[607.2 + 50, 185.2, 607.2 + 50 - 718.9 * 0.54 / 20, 185.2]])
r = triangulate_with_uncertainty(px, rig, pixel_sigma=0.25, calibration_sigma={"sigma_yaw_deg": 0.005})
assert r.points.shape == (1, 3)
"""


def _matrix(name: str, rows: int, cols: int, values) -> str:
    return (f"{name}: !!opencv-matrix\n   rows: {rows}\n   cols: {cols}\n   dt: d\n"
            f"   data: [ {', '.join(repr(float(v)) for v in values)} ]\n")


def real_calibration_file(folder: Path) -> Path:
    """An OpenCV FileStorage file of the shipped chessboard calibration's rectified rig and bootstrap covariance
    (tests/trust/test_correlated.py's, rounded): correlated parameters, as every real calibration's are, its pitch
    sigma (0.41 deg) its own (within the pitch's bound, 1 deg)."""
    sys.path.insert(0, str(ROOT / "tests" / "trust"))
    from test_correlated import REAL_B, REAL_CORRELATION, REAL_F, REAL_SIGMAS

    f, cx, cy = REAL_F, 337.68, 243.91
    s = REAL_SIGMAS.copy()
    cov = REAL_CORRELATION * (s[:, None] * s[None, :])
    path = folder / "real_rig.yaml"
    path.write_text("%YAML:1.0\n---\nimage_width: 640\nimage_height: 480\n"
                    + _matrix("P1", 3, 4, [f, 0, cx, 0, 0, f, cy, 0, 0, 0, 1, 0])
                    + _matrix("P2", 3, 4, [f, 0, cx, -f * REAL_B, 0, f, cy, 0, 0, 0, 1, 0])
                    + _matrix("rig_covariance", 6, 6, cov.ravel()))
    return path


def fresh_clone(tmp: Path, *config) -> float:
    dest = tmp / f"clone{len(list(tmp.iterdir()))}"
    subprocess.run(["git", "clone", "-q", str(ROOT), str(dest)], check=True)
    return timed([PY, "-m", "snakemake", "--cores", "2", *config], cwd=dest)


def main(full: bool, suite: bool, lookups: bool = False):
    rows = []
    if not lookups:
        with tempfile.TemporaryDirectory() as tmp:
            tmp = Path(tmp)
            rows.append(("CI config, fresh clone, 2 cores", fresh_clone(tmp, "--configfile", "config/ci.yaml"), 50))
            if full:
                rows.append(("full chapter config (PDF included), fresh clone, 2 cores",
                             fresh_clone(tmp, "--config", "report={chapter_pdf: true}"), 300))
        rows.append(("fast tier: pytest -q -n 2 -m 'not workflow'", timed(
            [PY, "-m", "pytest", "-q", "-n", "2", "-m", "not workflow", "-p", "no:cacheprovider"], ROOT), 45))
    if suite:
        suite_cmd = [PY, "-m", "pytest", "-q", "-n", "2", "-p", "no:cacheprovider"]
        rows.append(("whole suite: pytest -q -n 2", timed(suite_cmd, ROOT), 300))
    advise = [PY, "-m", "stereo_uq", "advise", *RIG]
    rows.append(("advise (the shipped curves' lookup)", best_of(advise), None))
    rows.append(("advise --verify", best_of(advise + ["--verify"]), 3))
    rows.append(("advise --sigma-yaw-deg 0.005 (the calibrated curves' lookup)",
                 best_of(advise + ["--sigma-yaw-deg", "0.005"]), 2))
    realistic = ["--sigma-focal-px", "0.8", "--sigma-baseline-m", "0.001", "--sigma-yaw-deg", "0.02"]
    rows.append(("advise " + " ".join(realistic) + " (f and b by the curves' scale ratio)",
                 best_of(advise + realistic), 2))
    sweep_same = (f"from stereo_uq.trust.advice import advise; advise({RIG[1]}, {RIG[3]}, {RIG[5]}, "
                  "calibration={'sigma_focal_px': 0.8, 'sigma_baseline_m': 0.001, 'sigma_yaw_deg': 0.02})")
    rows.append(("the same by the ensemble sweep it took before the scale ratio was keyed (baseline of the ratio)",
                 best_of([PY, "-c", sweep_same], 1), None))
    rows.append(("ratio of the two rows above, sweep / lookup (x, not seconds)", rows[-1][1] / rows[-2][1], None))
    real = ["--sigma-focal-px", "0.8", "--sigma-baseline-m", "0.001", "--sigma-cx-px", "1.56", "--sigma-cy-px", "1.5",
            "--sigma-yaw-deg", "0.02", "--sigma-pitch-deg", "0.31"]
    rows.append(("advise " + " ".join(real) + " (a real calibration's sigmas: cx twins, f and b sets, the pitch "
                 "within its bound)", best_of(advise + real), 2))
    sweep_real = (f"from stereo_uq.trust.advice import advise; advise({RIG[1]}, {RIG[3]}, {RIG[5]}, "
                  "calibration={'sigma_focal_px': 0.8, 'sigma_baseline_m': 0.001, 'sigma_cx_px': 1.56, "
                  "'sigma_cy_px': 1.5, 'sigma_yaw_deg': 0.02, 'sigma_pitch_deg': 0.31})")
    rows.append(("the same by the ensemble sweep it took before cx, cy and the pitch were keyed or bounded there",
                 best_of([PY, "-c", sweep_real], 1), None))
    rows.append(("ratio of the two rows above, sweep / lookup (x, not seconds)", rows[-1][1] / rows[-2][1], None))
    with tempfile.TemporaryDirectory() as tmp:
        real_file = ["--calibration", str(real_calibration_file(Path(tmp))), "--sigma-px", "0.3"]
        what = ("advise --calibration (a real calibration's correlated covariance, its own pitch; 640 x 480 "
                "at 0.3 px: looked up in independent brackets)")
        rows.append((what, best_of([PY, "-m", "stereo_uq", "advise", *real_file]), 2))
        sweep_file = ("import sys; from stereo_uq.trust import curve_corr; "
                      "curve_corr.DECORRELATION_MAX = -1.0; from stereo_uq.cli.main import main; "
                      f"sys.exit(main(['advise', *{real_file!r}]))")
        rows.append(("the same by the ensemble sweep it took before correlations were looked up",
                     best_of([PY, "-c", sweep_file], 1), None))
    rows.append(("ratio of the two rows above, sweep / lookup (x, not seconds)", rows[-1][1] / rows[-2][1], None))
    rows.append(("advise --sigma-yaw-deg 0.005 --sigma-focal-px 0.5 --verify", best_of(
        advise + ["--sigma-yaw-deg", "0.005", "--sigma-focal-px", "0.5", "--verify"], 1), None))
    rows.append(("advise --sigma-yaw-deg 0.1 (beyond the calibrated curves: an ensemble sweep)",
                 best_of(advise + ["--sigma-yaw-deg", "0.1"], 1), None))
    rows.append(("triangulate_with_uncertainty on 1e6 points, fresh process", best_of([PY, "-c", API], 2), None))
    rows.append(("the first triangulate_with_uncertainty(..., calibration_sigma=...) call, fresh process",
                 best_of([PY, "-c", API_CALIBRATED]), 2))
    print(f"machine: {machine()}, {time.strftime('%Y-%m-%d')}")
    print("| what | seconds | target |")
    print("| --- | --- | --- |")
    for what, t, target in rows:
        verdict = "" if target is None else (f"<= {target} (met)" if t <= target else f"<= {target} (not met)")
        print(f"| {what} | {t:.1f} | {verdict} |")


if __name__ == "__main__":
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--full", action="store_true", help="also the full chapter config (minutes)")
    ap.add_argument("--suite", action="store_true", help="also the whole test suite (minutes)")
    ap.add_argument("--lookups", action="store_true", help="only advise's and the library's timings (no clone, no tests)")
    a = ap.parse_args()
    main(a.full, a.suite, a.lookups)
