"""The CI config through Snakemake's SLURM executor on a single-node cluster started here,
compared with a local run (identical Parquet contents apart from wall-clock columns)."""

import os
import shutil
import subprocess

import pandas as pd
import pytest
from workflow_helpers import ROOT, make_project, parquet_contents, snakemake

DATA = ["scenes/*.parquet", "montecarlo/*.parquet", "propagated/*/*.parquet", "metrics/*.parquet"]
CLUSTER = ROOT / "tests" / "slurm" / "cluster.sh"


#: The test installs slurm-wlm and munge, edits /etc and starts daemons: only on CI or when asked for.
OPT_IN = "STEREO_UQ_SLURM_TEST"


@pytest.fixture(scope="module")
def slurm():
    if not (os.environ.get("CI") or os.environ.get(OPT_IN) == "1"):
        pytest.skip(f"changes the machine (installs SLURM, edits /etc, starts daemons): runs on CI or with {OPT_IN}=1")
    if os.geteuid() != 0 or shutil.which("apt-get") is None:
        if os.environ.get("CI"):
            pytest.fail("the SLURM test needs root and apt-get on CI")
        pytest.skip("needs root and apt-get to install and start slurm-wlm and munge")
    up = subprocess.run(["bash", str(CLUSTER), "up"], capture_output=True, text=True, timeout=900)
    assert up.returncode == 0, up.stdout + up.stderr
    yield
    subprocess.run(["bash", str(CLUSTER), "down"], capture_output=True, text=True, timeout=120)


def test_slurm_run_equals_local_run(slurm, ci_run, tmp_path):
    local = ci_run
    cluster = make_project(tmp_path / "cluster")
    # what is compared (DATA): every scenario's metrics and what they are made of, not the rest of `data` (the real
    # calibration's verdict alone is 40 s of one core, and nothing of it is compared)
    metrics = sorted(str(p.relative_to(local)) for p in (local / "results" / "metrics").glob("*.parquet"))
    assert metrics
    snakemake(cluster, *metrics, "--workflow-profile", "workflow/profiles/slurm", "--configfile", "config/ci.yaml",
                    "--slurm-status-command", "squeue", "--slurm-init-seconds-before-status-checks", "2",
                    timeout=900)
    # the Monte Carlo shards really ran as SLURM jobs; local rules did not
    import re

    for log in (cluster / "logs" / "montecarlo_shard").rglob("*.log"):
        assert re.search(r"SLURM job \d+", log.read_text()), log
    assert "SLURM job none" in (cluster / "logs" / "scenes" / "depth.log").read_text()
    a = {k: v for p in DATA for k, v in parquet_contents(local, p).items()}
    b = {k: v for p in DATA for k, v in parquet_contents(cluster, p).items()}
    assert set(a) == set(b) and a
    for k in a:
        pd.testing.assert_frame_equal(a[k], b[k], check_exact=True, obj=k)
