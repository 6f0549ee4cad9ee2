"""End-to-end tests: the workflow on the CI config, run by snakemake itself in temporary copies."""

import os
import re

import numpy as np
import pandas as pd
import pytest
import yaml
from workflow_helpers import ROOT, make_project, snakemake

FIGURES = ["linearisation_1d", "unscented_1d", "scene_layout", "ellipses_topview", "bias_vs_depth",
           "covariance_error_vs_depth", "divergence_vs_depth", "coverage_vs_depth", "error_vs_noise",
           "error_vs_baseline", "regime_map", "ut_parameters", "realdata_errors", "realdata_locking", "realdata_matches",
           "realdata_coverage", "noise_model_coverage", "threshold_vs_limit", "calibration_share",
           "calibration_real_correlation", "realdata_levels"]
TABLES = ["setup", "accuracy_summary", "runtime", "regime_map", "estimand_sensitivity", "realdata_noise",
          "realdata_coverage", "calibration_share", "calibration_real", "realdata_levels", "realdata_sparsification"]
DATA = ["montecarlo/*.parquet", "propagated/*/*.parquet", "metrics/*.parquet", "scenes/*.parquet"]


def _load_ci():
    from workflow_helpers import ROOT

    return yaml.safe_load((ROOT / "config" / "ci.yaml").read_text())


def test_every_job_wrote_its_log(ci_run):
    """Every rule declares a log; every job writes it (figures, tables and the chapter included)."""
    logs = sorted((ci_run / "logs").rglob("*.log"))
    empty = [str(p.relative_to(ci_run)) for p in logs if p.stat().st_size == 0]
    assert not empty, empty
    for name in FIGURES:
        assert "wrote" in (ci_run / "logs" / "figures" / f"{name}.log").read_text(), name
    for name in TABLES:
        assert "wrote" in (ci_run / "logs" / "tables" / f"{name}.log").read_text(), name
    assert (ci_run / "logs/montecarlo_shard/depth/shard-0.log").read_text().count("samples") >= 2


def _metrics(project, geometry=None, gaussian=True):
    """Every metrics table (of the scenarios under the chapter's Gaussian pixel noise and an exactly known rig,
    unless ``gaussian=False``)."""
    other = ({n for n, sc in _load_ci()["scenarios"].items() if "noise_model" in sc or "calibration" in sc}
             if gaussian else set())
    m = pd.concat([pd.read_parquet(p) for p in sorted((project / "results/metrics").glob("*.parquet"))
                   if p.stem not in other], ignore_index=True)
    return m if geometry is None else m[m["geometry"] == geometry]


def test_outputs_are_sane(ci_run):
    m = pd.read_parquet(ci_run / "results/metrics/depth.parquet")
    far = m[m["z_true_m"] == m["z_true_m"].max()].set_index("method")
    # at the far end of the depth sweep, the UT mean depth is closer to MC than linearisation's
    assert abs(far.loc["unscented", "mean_err_z_m"]) < abs(far.loc["linearised", "mean_err_z_m"])
    # linearisation is biased low by about Sibley's Z sigma_d^2 / d^2
    lin = m[(m["method"] == "linearised") & (m["d_over_sigma_d"] > 5)].sort_values("z_true_m")
    sib = lin["z_true_m"] / lin["d_over_sigma_d"] ** 2
    np.testing.assert_allclose(-lin["mean_err_z_m"], sib, rtol=0.5, atol=4 * lin["mean_err_z_m_se"].max())
    # the estimand removes samples only where d_min is within reach, and counts them
    mc = pd.read_parquet(ci_run / "results/montecarlo/depth.parquet").sort_values("point_id")
    rf = mc["rejected_fraction"].to_numpy()
    assert np.all(np.diff(rf) >= 0) and 0 < rf[-1] < 0.01 and rf[0] == 0
    # on the declared estimand the depth variance converges at every point, the deepest included
    assert not mc["moments_unstable"].any(), mc["var_z_rel_se"]
    # every number is finite where it is defined; undefined values are flagged, never silent
    assert m["ref_available"].all() and m["hellinger_available"].all()  # the depth sweep is rectified
    defined = m[m["method_valid"] & (m["representation"] == "cartesian")]
    assert np.isfinite(defined.select_dtypes("number").to_numpy()).all()
    undefined = m[~m["method_valid"]]
    assert set(undefined["method"]) <= {"gauss_hermite", "second_order", "cubature", "unscented"}
    prop = pd.read_parquet(ci_run / "results/propagated/depth/gauss_hermite.parquet")
    assert (prop["valid"] == (prop["failure"] == "")).all()
    meta = __import__("pyarrow.parquet", fromlist=["x"]).read_schema(ci_run / "results/montecarlo/depth.parquet").metadata
    prov = __import__("json").loads(meta[b"stereo_uq.provenance"])
    assert prov["package_versions"]["numpy"] == np.__version__ and "params_hash" in prov


def test_every_output_is_readable_by_group_and_others_under_umask_022(ci_run):
    """The CI run ran under umask 022: every file it wrote under results/ and report/ (Parquet through the
    atomic writes, figures, tables, the chapter and its PDF) is 0644, shareable without a chmod."""
    files = [p for d in ("results", "report") for p in (ci_run / d).rglob("*") if p.is_file()]
    assert len(files) > 100
    modes = {str(p.relative_to(ci_run)): p.stat().st_mode & 0o777 for p in files}
    assert {k: oct(v) for k, v in modes.items() if v != 0o644} == {}


def test_an_atomic_write_takes_the_umask_mode(tmp_path):
    from stereo_uq.pipeline.store import atomic_path, current_umask

    old = os.umask(0o027)
    try:
        assert current_umask() == 0o027
        with atomic_path(tmp_path / "x.txt") as tmp:
            tmp.write_text("x")
    finally:
        os.umask(old)
    assert (tmp_path / "x.txt").stat().st_mode & 0o777 == 0o640


def test_every_results_table_records_the_same_config_sha256_and_seed(ci_run):
    import json

    import pyarrow.parquet as pq

    from stereo_uq.pipeline.store import config_sha256

    tables = sorted((ci_run / "results").rglob("*.parquet"))
    assert len(tables) > 30
    provs = [json.loads(pq.read_schema(p).metadata[b"stereo_uq.provenance"]) for p in tables]
    shas = {p.get("config_sha256") for p in provs}
    assert len(shas) == 1 and None not in shas, shas
    assert {p.get("seed") for p in provs} == {_load_ci()["seed"]}
    (sha,) = shas
    record = json.loads((ci_run / "results" / "provenance" / f"config-{sha[:16]}.json").read_text())
    assert record["config_sha256"] == sha == config_sha256(record["config"])
    for key, value in _load_ci()["montecarlo"].items():  # the recorded config is the one the run was given
        assert record["config"]["montecarlo"][key] == value, key


def test_monte_carlo_agrees_with_the_reference_at_every_rectified_point(ci_run):
    """Mean and std of Z: MC and the quadrature reference of the same estimand, within 4 MC standard errors."""
    m = _metrics(ci_run, "rectified").drop_duplicates(["scenario", "point_id"])
    assert len(m) >= 15 and m["ref_available"].all()
    assert np.all(np.abs(m["mc_mean_z_m"] - m["ref_mean_z_m"]) < 4 * m["mc_mean_z_se_m"]), m["mc_minus_ref_z_in_se"]
    assert np.all(np.abs(m["mc_std_z_m"] - m["ref_std_z_m"]) < 4 * m["mc_std_z_se_m"]), m["mc_minus_ref_std_z_in_se"]
    deepest = m[m["z_true_m"] == m["z_true_m"].max()]
    assert (deepest["d_over_sigma_d"] < 4).all()  # the check includes the far, strongly non-linear end
    # the counted rejection is the closed-form mass below d_min
    np.testing.assert_allclose(m["rejected_fraction"], m["ref_rejected_fraction"],
                               atol=4 * np.sqrt(m["ref_rejected_fraction"].max() / 1e5) + 1e-12)


def test_the_calibrated_ensemble_is_judged_by_both_criteria(ci_run):
    """A rig drawn for every sample: the Hellinger distance is to the ensemble's mixture density (issue 28,
    item 1), no quadrature reference (said in the columns); the inverse-depth Gaussian of the augmented input
    is all but exact (yaw is a disparity offset, focal length and baseline scale 1/Z), the Cartesian ones no
    nearer than the Gaussian of the ensemble's own moments; every method covers the ensemble near 95 %."""
    (name,) = [n for n, sc in _load_ci()["scenarios"].items() if "calibration" in sc]
    m = pd.read_parquet(ci_run / f"results/metrics/{name}.parquet")
    assert m["hellinger_available"].all() and np.isfinite(m.loc[m["method_valid"], "hellinger_exact"]).all()
    inv = m[m["method"] == "inverse_depth"]
    assert (inv["hellinger_exact"] < 3 * inv["hellinger_exact_se"] + 0.005).all(), inv
    cart = m[(m["method"] != "inverse_depth") & m["method_valid"]]
    floor = cart["hellinger_exact_mc_gaussian"] - 3 * np.hypot(cart["hellinger_exact_se"],
                                                               cart["hellinger_exact_mc_gaussian_se"])
    assert (cart["hellinger_exact"] >= floor).all()
    assert not m["ref_available"].any() and m["ref_mean_z_m"].isna().all()
    lin = m[(m["method"] == "linearised") & m["method_valid"]]
    assert len(lin) and np.all(np.abs(lin["coverage"] - 0.95) < 0.03), lin[["z_true_m", "coverage"]]
    pixel_only = pd.read_parquet(ci_run / "results/metrics/depth.parquet")
    assert (m["mc_std_z_m"].min() > 0) and set(m["method"]) == set(pixel_only["method"])


def test_inverse_depth_gaussian_covers_nominally_everywhere(ci_run):
    m = _metrics(ci_run)
    inv = m[m["method"] == "inverse_depth"]
    assert set(inv["geometry"]) >= {"rectified", "verged_dlt"} and inv["method_valid"].all()
    rect = inv[inv["geometry"] == "rectified"]
    se = np.sqrt(0.95 * 0.05 / rect["coverage_samples"])
    assert np.all(np.abs(rect["coverage"] - 0.95) < 3 * se), rect[["z_true_m", "coverage"]]
    assert (rect["hellinger_exact"] < 0.05).all()  # exact but for the estimand's truncation
    # Cartesian-unit metrics do not apply to it: NaN, with the representation saying why
    assert (inv["representation"] == "inverse_depth").all() and inv["mean_err_z_m"].isna().all()


def test_regime_rows_are_crossed_with_intervals_or_trusted(ci_run):
    thr = pd.read_csv(ci_run / "report/tables/regime_map.csv", comment="#")
    assert set(thr["status"]) <= {"crossed", "crossed (method undefined beyond)", "trusted over the whole range"}
    assert not thr["status"].str.contains("unstable").any()
    assert (thr["threshold_low"] <= thr["threshold"]).all() and (thr["threshold"] <= thr["threshold_high"]).all()
    assert {"coverage", "hellinger", "kl", "verdict"} == set(thr["criterion"])


def test_thresholds_of_two_seeds_agree_within_their_intervals(ci_run, tmp_path):
    cfg = _load_ci()
    cfg["seed"] = cfg["seed"] + 1
    project = make_project(tmp_path / "seed2")
    (project / "config" / "run.yaml").write_text(yaml.safe_dump(cfg))
    snakemake(project, "results/regime/thresholds.parquet", "--cores", "2", "--configfile", "config/run.yaml")
    a = pd.read_parquet(ci_run / "results/regime/thresholds.parquet").set_index(["method", "criterion"])
    b = pd.read_parquet(project / "results/regime/thresholds.parquet").set_index(["method", "criterion"])
    assert not a["threshold"].equals(b["threshold"])  # really another draw
    half = lambda t: (t["threshold_high"] - t["threshold_low"]) / 2  # noqa: E731
    gap = (a["threshold"] - b["threshold"]).abs()
    tol = half(a) + half(b) + 1e-9 * a["threshold"]
    assert (gap <= tol).all(), pd.DataFrame({"a": a["threshold"], "b": b["threshold"], "tol": tol})[gap > tol]


def test_second_run_has_nothing_to_do(ci_run):
    out = snakemake(ci_run, "-n", "--configfile", "config/ci.yaml").stdout
    assert "Nothing to be done" in out


def test_changing_one_scenario_reruns_only_its_jobs(ci_run, tmp_path):
    cfg = _load_ci()
    cfg["scenarios"]["lateral"]["values"] = [-10.0, 0.0, 10.0]
    path = tmp_path / "changed.yaml"
    path.write_text(yaml.safe_dump(cfg))
    out = snakemake(ci_run, "-n", "--configfile", str(path)).stdout
    scenarios = set(re.findall(r"scenario=(\w+)", out))
    assert scenarios == {"lateral"}, scenarios
    assert "rule montecarlo_shard" in out


def test_ci_dag_contains_only_ci_scenarios(tmp_path):
    project = make_project(tmp_path / "p")
    out = snakemake(project, "-n", "--configfile", "config/ci.yaml").stdout
    counts = dict(re.findall(r"^(\w+)\s+(\d+)$", out, re.M))
    cfg = _load_ci()
    n_scen = len(cfg["scenarios"])
    assert int(counts["montecarlo_shard"]) == n_scen * cfg["montecarlo"]["shards"]
    assert int(counts["scenes"]) == n_scen
    # one job per scenario merges its shards, writes every method's file and judges them (issue 29)
    assert int(counts["metrics"]) == n_scen and "propagate" not in counts and "montecarlo_merge" not in counts


@pytest.mark.parametrize("edit,needle", [
    (lambda c: c.update(colour="blue"), "colour"),
    (lambda c: c["noise"].update(sigma_px=-0.5), "sigma_px"),
    (lambda c: c["rig"].update(baseline_m=0), "baseline_m"),
    (lambda c: c["montecarlo"].update(samples="many"), "samples"),
    (lambda c: c["scenarios"]["lateral"].update(values=[0.0, 80.0]), "scenarios.lateral"),
    (lambda c: c["methods"].setdefault("unscented", {}).update(kappa=-4.5), "methods.unscented"),
])
def test_bad_config_fails_before_any_job(tmp_path, edit, needle):
    project = make_project(tmp_path / "p")
    cfg = _load_ci()
    edit(cfg)
    (project / "config" / "bad.yaml").write_text(yaml.safe_dump(cfg))
    proc = snakemake(project, "--cores", "1", "--configfile", "config/bad.yaml", check=False)
    assert proc.returncode != 0
    assert needle in proc.stdout + proc.stderr
    # one line naming the key, not a dump of the schema and the config
    assert len((proc.stdout + proc.stderr).strip().splitlines()) <= 6, proc.stderr
    assert not (project / "results").exists()


def test_one_setting_override_and_a_calibration_file(tmp_path):
    from testdata import KITTI_00

    project = make_project(tmp_path / "p")
    out = snakemake(project, "-n", "--configfile", "config/ci.yaml", "--config", "noise={sigma_px: 1.0}").stdout
    assert "montecarlo_shard" in out
    cfg = _load_ci()
    for k in ("focal_px", "baseline_m", "cx", "cy"):
        cfg["rig"].pop(k)
    cfg["rig"]["calibration"] = "kitti.txt"
    (project / "kitti.txt").write_text(KITTI_00)
    (project / "config" / "cal.yaml").write_text(yaml.safe_dump(cfg))
    snakemake(project, "results/scenes/depth.parquet", "--cores", "1", "--configfile", "config/cal.yaml")
    scene = pd.read_parquet(project / "results/scenes/depth.parquet")
    assert (scene["focal_px"] == 718.856).all() and np.allclose(scene["baseline_m"], 386.1448 / 718.856)
    # over a shipped config, on the command line: the file's values replace focal_px and the rest
    over = snakemake(project, "-n", "--configfile", "config/ci.yaml", "--config", "rig={calibration: kitti.txt}")
    assert "replaces rig.focal_px, rig.baseline_m, rig.cx, rig.cy" in over.stderr
    bad = snakemake(project, "-n", "--configfile", "config/ci.yaml", "--config", "rig={calibration: nope.txt}",
                    check=False)
    assert bad.returncode != 0 and "rig.calibration: nope.txt: calibration file does not exist" in bad.stdout + bad.stderr


def test_lint_has_no_findings(tmp_path):
    """issue 37: snakemake --lint is clean (every rule that runs code names the conda environment), and the
    environment pins what environment.txt pins (the conda names of the same releases)."""
    project = make_project(tmp_path / "p")
    out = snakemake(project, "--lint", "--configfile", "config/ci.yaml", check=False)
    text = out.stdout + out.stderr
    findings = [line.strip() for line in text.splitlines() if line.strip().startswith("* ")]
    assert out.returncode == 0 and not findings and "Congratulations" in text, text[-3000:]
    env = yaml.safe_load((project / "workflow/envs/stereo_uq.yaml").read_text())
    conda_pins = dict(d.split("=", 1) for d in env["dependencies"] if isinstance(d, str) and "=" in d)
    pip_pins = {}
    for line in (ROOT / "environment.txt").read_text().splitlines():
        req = line.split("#", 1)[0].strip()
        if "==" in req:
            name, version = req.split("==")
            pip_pins[name.lower().replace("-", "_")] = version
    renamed = {"matplotlib-base": "matplotlib"}
    for name, version in conda_pins.items():
        if name == "python":
            continue
        assert pip_pins[renamed.get(name, name).replace("-", "_")] == version, name
    assert (project / "workflow/envs/stereo_uq.post-deploy.sh").exists()


def test_chapter_fragment_and_report(ci_run, tmp_path):
    tex = (ci_run / "report" / "chapter3_results.tex").read_text()
    for name in FIGURES:
        assert f"figures/{name}.pdf" in tex
    for name in TABLES:
        assert f"tables/{name}.tex" in tex
    assert "\\providecommand{\\SUQLinCoverageDepthM}{" in tex and "\\providecommand{\\SUQSibleyRatio}{" in tex
    assert "d/sigma_d" not in tex and "$d/\\sigma_d" in tex  # maths typeset, not escaped text
    assert all(ord(ch) < 128 for ch in tex), "non-ASCII characters in the LaTeX fragment"
    # issue 28, item 8: the ensemble sentence names what the scenario draws and what it leaves out
    assert "With focal 0.5 px, baseline 0.0005 m, yaw 0.005 deg drawn in the Monte Carlo as well; not cx, cy, pitch" in tex
    # issue 38: the real calibration's paragraph, its numbers the tables', and the table's columns
    real = pd.read_csv(ci_run / "report/tables/calibration_real.csv", comment="#")
    for col in ("parameter", "value", "unit", "sigma_jacobian", "sigma_bootstrap", "sigma_bootstrap_se", "ratio"):
        assert col in real, col
    verdict = pd.read_parquet(ci_run / "results/calibration/real_verdict.parquet")
    assert set(verdict["sigmas"]) == {"assumed", "real_jacobian", "real_bootstrap", "real_bootstrap_correlated"}
    assert "A real stereo calibration of OpenCV's 13 chessboard pairs" in tex
    from stereo_uq.report.numfmt import interval

    for _, r in verdict.iterrows():  # a crossing with its interval; the whole range as a bound, no fake interval
        whole = r["status"] == "trusted over the whole range"
        said = interval(r["max_depth_m"], r["max_depth_low_m"], r["max_depth_high_m"], 3)
        assert (said not in tex) if whole else (said in tex), r["sigmas"]
    out = snakemake(ci_run, "--report", "report/report.html", "--configfile", "config/ci.yaml")
    html = (ci_run / "report" / "report.html").read_text(errors="replace")
    assert "Regime map" in html and "regime_map.png" in html, out.stdout[-2000:]
    for name in TABLES:  # the tables are in the report too, from the same builder as the LaTeX
        assert f"{name}.html" in html, name


def _need_pdflatex():
    import os
    import shutil

    if shutil.which("pdflatex") is None:
        if os.environ.get("CI"):
            pytest.fail("pdflatex is not installed on CI (.ci/run installs texlive-latex-base)")
        pytest.skip("pdflatex not installed (.ci/run installs it)")


def test_chapter_pdf_compiles_without_overfull_boxes_or_undefined_references(ci_run):
    from stereo_uq.report.chapter import check_latex_log

    _need_pdflatex()
    pdf = ci_run / "report" / "chapter3.pdf"
    assert pdf.stat().st_size > 100_000  # built by the default target where pdflatex exists
    log = (ci_run / "logs" / "chapter.log").read_text(errors="replace")
    assert "Output written on chapter3.pdf" in log
    assert check_latex_log(log) == []
    assert "Overfull" not in log and "undefined" not in log.lower().replace("undefined references", "")
    tex = (ci_run / "report" / "chapter3.tex").read_text()
    assert "textwidth=455.24pt" in tex and "11pt" in tex


def test_check_latex_log_finds_what_a_thesis_must_not_have():
    from stereo_uq.report.chapter import check_latex_log

    log = ("Overfull \\hbox (3.5pt too wide) in paragraph at lines 6--48\n"
           "LaTeX Warning: Reference `fig:x' on page 2 undefined on input line 5.\n"
           "! LaTeX Error: File `figures/missing.pdf' not found.\nUnderfull \\hbox (badness 10000)\n")
    assert len(check_latex_log(log)) == 3


def test_figures_are_drawn_at_the_text_width(ci_run):
    text_width_bp = 455.24 / 72.27 * 72  # the CI config's report.text_width_pt (default) in PDF points
    for name in FIGURES:
        data = (ci_run / "report" / "figures" / f"{name}.pdf").read_bytes()
        box = [float(v) for v in re.search(rb"/MediaBox\s*\[\s*([\d.\s]+)\]", data).group(1).split()]
        assert box[2] - box[0] <= text_width_bp + 0.01 and box[2] - box[0] > 0.9 * text_width_bp, (name, box)


_SIG = re.compile(r"(?<![\d.{])(\d+)\.(\d+)")


def test_latex_tables_are_thesis_grade(ci_run):
    for name in TABLES:
        tex = (ci_run / "report" / "tables" / f"{name}.tex").read_text()
        assert "\\resizebox" not in tex and "\\small" not in tex and "\\toprule" in tex
        header = tex.split("\\toprule\n", 1)[1].split("\n", 1)[0]
        assert not re.search(r"[a-z]\\_[a-z]", header), (name, header)  # no raw snake_case column names
        body = tex.split("\\midrule\n", 1)[1]
        for line in body.splitlines():
            if line.startswith("\\multicolumn") or not line.strip() or line.startswith("\\"):
                continue
            for whole, frac in _SIG.findall(line):
                digits = (whole + frac).lstrip("0")
                assert len(digits) <= 4, (name, line)


def test_figures_target_redraws_without_monte_carlo(ci_run, tmp_path):
    import shutil

    project = tmp_path / "copy"  # this test deletes and edits files: never in the session's shared run
    shutil.copytree(ci_run, project, symlinks=True)
    fig = project / "report" / "figures" / "coverage_vs_depth.png"
    fig.unlink()
    out = snakemake(project, "figures", "--cores", "2", "--configfile", "config/ci.yaml").stdout
    assert fig.exists()
    assert "montecarlo_shard" not in out and "rule propagate" not in out and "rule metrics" not in out
    # editing one plotting script redraws only its section (one job, draw_depth, for the depth figures and
    # table; issue 29) and the fragment and PDF that include it
    script = project / "scripts" / "figure_bias_vs_depth.py"
    script.write_text(script.read_text() + "\n# edited\n")
    dry = snakemake(project, "-n", "--configfile", "config/ci.yaml").stdout
    rules = set(re.findall(r"^rule (\w+):", dry, re.M)) | set(re.findall(r"^localrule (\w+):", dry, re.M))
    allowed = {"draw_depth", "chapter_results", "chapter", "all"}
    assert rules <= allowed and "draw_depth" in rules, rules


def test_noise_model_sweeps_have_what_their_model_allows(ci_run):
    """Elliptical models: the exact density (Hellinger) but no quadrature reference; the empirical model:
    coverage only; all: the plain estimator, and every defined number finite."""
    for name, hell in (("depth_student_t", True), ("depth_contaminated", True), ("depth_empirical", False)):
        m = pd.read_parquet(ci_run / f"results/metrics/{name}.parquet")
        assert (m["hellinger_available"] == hell).all() and not m["ref_available"].any(), name
        ok = m[m["method_valid"]]
        assert np.isfinite(ok["coverage"]).all() and (ok["hellinger_exact"].notna() == hell).all(), name
        mc = pd.read_parquet(ci_run / f"results/montecarlo/{name}.parquet")
        assert (mc["estimator"] == "plain").all()
    t = pd.read_parquet(ci_run / "results/metrics/depth_student_t.parquet")
    assert (t.loc[t["method_valid"], "hellinger_exact"] > 0.1).all()  # no Gaussian describes a 3-dof t


def test_the_full_config_reuses_the_shipped_curves_computed_with_its_settings(tmp_path):
    """Issue 29: the chapter config's curves are the shipped ones (same settings, seed and estimand), so the
    full run copies them instead of recomputing the same numbers; other settings, or reuse_shipped: false,
    compute them."""
    from stereo_uq.trust.curves import shipped_settings_match

    project = make_project(tmp_path / "p")
    jobs = lambda out: set(re.findall(r"^(?:local)?rule (\w+):", out, re.M))  # noqa: E731
    full = snakemake(project, "-n").stdout
    assert "regime_curves" in jobs(full) and "regime_curves_part" not in jobs(full)
    again = snakemake(project, "-n", "--config", "regime_curves={reuse_shipped: false}").stdout
    assert "regime_curves_part" in jobs(again)
    assert "regime_curves_part" in jobs(snakemake(project, "-n", "--configfile", "config/ci.yaml").stdout)
    shipped = {"corr_u": [-0.5, 0.0, 0.5, 0.9], "dense": [[3.0, 4.6], [4.5, 6.5], [9.0, 14.0]], "dense_points": 12,
               "invariance_samples": 262144, "noise_models": [{"dof": 3.0, "model": "student_t"}, {
                   "model": "contaminated", "outlier_fraction": 0.1, "outlier_scale": 10.0}], "points": 32,
               "ratio_max": 80.0, "ratio_min": 3.0, "samples": 1048576, "reuse_shipped": True,
               "calibration": {"input_dims": [5, 6, 7, 8, 9, 10], "samples": 262144,
                               "yaw_ratios": [0.1, 0.2, 0.35, 0.5, 0.75, 1.0], "scale_ratios": [0.005, 0.01, 0.02],
                               "scale_yaw_ratios": [0.0, 0.2, 0.5, 1.0], "scale_axis_offsets": [0.5],
                               "cx_ratios": [30.0], "scale_parameters": ["focal", "baseline"]}}
    assert shipped_settings_match(shipped, 20261213, 0.25)
    assert not shipped_settings_match(dict(shipped, calibration={"yaw_ratios": [0.5], "input_dims": [5],
                                                                 "samples": 262144}), 20261213, 0.25)
    assert not shipped_settings_match(dict(shipped, samples=2**19), 20261213, 0.25)
    assert not shipped_settings_match(shipped, 1, 0.25)
