"""Faults: a killed workflow resumes to identical results; a failing shard fails alone; corrupt
Parquet is detected and named."""

import os
import shutil
import signal
import subprocess
import time

import pandas as pd
import yaml
from workflow_helpers import SNAKEMAKE, make_project, parquet_contents, snakemake

from stereo_uq.pipeline import store as io
from stereo_uq.propagation.registry import METHODS



def _config(project, **mc):
    cfg = yaml.safe_load((project / "config" / "ci.yaml").read_text())
    cfg["scenarios"] = {"depth": cfg["scenarios"]["depth"], "noise": cfg["scenarios"]["noise"]}
    cfg["methods"]["enabled"] = ["linearised", "unscented"]
    cfg["montecarlo"].update(mc)
    return cfg


def _write(project, cfg, name):
    (project / "config" / name).write_text(yaml.safe_dump(cfg))
    return f"config/{name}"


def test_sigkill_then_unlock_and_rerun_on_one_core_equals_uninterrupted(ci_run, tmp_path):
    """Two scenarios' metrics (their Monte Carlo, propagation and metrics jobs) in four shards each, killed mid
    Monte Carlo, unlocked and resumed on one core: the same bits as the uninterrupted two-core CI run in one shard
    each (a scenario's results depend on its own settings and seed only, not on the shard count or the cores,
    so the CI run's files are the reference)."""
    scenarios = ("depth", "noise")
    targets = [f"results/metrics/{s}.parquet" for s in scenarios]
    data = [f"{kind}/{s}{suffix}" for s in scenarios for kind, suffix in
            (("montecarlo", ".parquet"), ("propagated", "/*.parquet"), ("metrics", ".parquet"))]
    want = {k: v for p in data for k, v in parquet_contents(ci_run, p).items()}
    run = make_project(tmp_path / "run")
    four = yaml.safe_load((run / "config" / "ci.yaml").read_text())
    four["montecarlo"]["shards"] = 4
    cf = _write(run, four, "four.yaml")
    proc = subprocess.Popen(SNAKEMAKE + [*targets, "--cores", "2", "--configfile", cf], cwd=run,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)
    shards = run / "results" / "montecarlo"
    deadline = time.time() + 120
    while time.time() < deadline and not list(shards.rglob("shard-*.parquet")):
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGKILL)  # the workflow and its running jobs, mid Monte Carlo
    proc.wait()
    n_shards = len(list(shards.rglob("shard-*.parquet")))
    total = four["montecarlo"]["shards"] * len(scenarios)  # this run's shards (the CI run's one a scenario is not it)
    assert 0 < n_shards < total, "kill came too late"
    for p in (run / "results").rglob("*.parquet"):  # every Parquet file that exists is complete and readable
        pd.read_parquet(p)
    snakemake(run, "--unlock", "--configfile", cf)
    # resumed with one core: the Parquet contents do not depend on --cores either (shard counts: test_pipeline)
    snakemake(run, *targets, "--cores", "1", "--rerun-incomplete", "--configfile", cf)
    got = {k: v for p in data for k, v in parquet_contents(run, p).items()}
    assert set(got) == set(want) and len(want) == 2 * (2 + len(METHODS))
    for k in want:
        pd.testing.assert_frame_equal(got[k], want[k], check_exact=True, obj=k)


#: Fault injection, the test's own (nothing of it is in the workflow): prepended to the project copy's shard script,
#: it makes the job of the shard named in the file FAIL_SHARD raise. Clearing the file changes no code and no
#: parameter, so that the rerun may recompute only the shard that failed.
_INJECT = """\
import pathlib as _pathlib

if "snakemake" in globals() and _pathlib.Path("FAIL_SHARD").is_file() \\
        and _pathlib.Path("FAIL_SHARD").read_text().strip() == snakemake.wildcards.shard:
    _pathlib.Path(snakemake.log[0]).parent.mkdir(parents=True, exist_ok=True)
    _pathlib.Path(snakemake.log[0]).write_text(f"shard {snakemake.wildcards.shard} fails on purpose\\n")
    raise RuntimeError(f"shard {snakemake.wildcards.shard} fails on purpose (FAIL_SHARD)")
"""


def test_failing_shard_fails_alone_and_rerun_recomputes_only_it(tmp_path):
    project = make_project(tmp_path / "p")
    script = project / "scripts" / "montecarlo_shard.py"
    script.write_text(_INJECT + script.read_text())
    (project / "FAIL_SHARD").write_text("1\n")
    cfg = _config(project, shards=2)
    targets = [f"results/montecarlo/{s}.parquet" for s in ("depth", "noise")]  # the Monte Carlo is what fails
    proc = snakemake(project, *targets, "--cores", "2", "--keep-going", "--configfile", _write(project, cfg, "f.yaml"),
                     check=False)
    assert proc.returncode != 0
    log = (project / "logs/montecarlo_shard/depth/shard-1.log").read_text()
    assert "fails on purpose" in log
    for scenario in ("depth", "noise"):
        assert (project / f"results/montecarlo/{scenario}/shard-0.parquet").exists()
        assert not (project / f"results/montecarlo/{scenario}/shard-1.parquet").exists()
    before = {p: p.stat().st_mtime_ns for p in (project / "results").rglob("shard-0.parquet")}
    (project / "FAIL_SHARD").unlink()
    fixed = _write(project, cfg, "f.yaml")
    dry = snakemake(project, *targets, "-n", "--configfile", fixed).stdout
    assert "shard=0" not in dry and "shard=1" in dry
    snakemake(project, *targets, "--cores", "2", "--configfile", fixed)
    assert before == {p: p.stat().st_mtime_ns for p in before}


def test_corrupt_shard_is_detected_and_named(ci_run, tmp_path):
    project = tmp_path / "p"
    shutil.copytree(ci_run, project, symlinks=True)  # a finished run (mtimes preserved)
    shard = project / "results/montecarlo/depth/shard-0.parquet"
    data = shard.read_bytes()
    shard.write_bytes(data[: len(data) // 3])  # truncated, e.g. by a crash of some other tool
    proc = snakemake(project, "data", "--cores", "1", "--configfile", "config/ci.yaml", check=False)
    assert proc.returncode != 0
    log = (project / "logs/montecarlo_merge/depth.log").read_text() + proc.stderr
    assert "shard-0.parquet: not a readable Parquet file" in log
    merged = project / "results/montecarlo/depth.parquet"
    if merged.exists():  # whatever exists is a complete table, never a partial merge
        io.read_table(merged, "montecarlo")
    # the other scenarios were not touched
    assert (project / "results/montecarlo/noise.parquet").stat().st_mtime_ns == \
        (ci_run / "results/montecarlo/noise.parquet").stat().st_mtime_ns
