"""Every rule script's entry point, run in-process from the exact ``snakemake`` object its rule
passed in the CI workflow run, reproduces that rule's outputs.

Snakemake hands a script its ``snakemake`` object pickled into a wrapper file; the session's
workflow run keeps those wrappers (``--skip-script-cleanup``, see ``conftest.ci_run``). Here each
rule's object is unpickled, its outputs and log are redirected to a temporary directory, and the
script is executed with ``runpy`` as Snakemake would: this covers each script's
``if "snakemake" in globals()`` block and ``main()`` directly, without a Snakemake process.
"""

import ast
import pickle
import runpy
import shutil
from pathlib import Path

import matplotlib.image
import pandas as pd
import pytest

ROOT = Path(__file__).resolve().parents[1]
SCRIPTS = sorted(p.name for p in (ROOT / "scripts").glob("*.py"))
#: Outputs that hold wall-clock measurements: compared for existence and shape only.
TIMED = {"table_runtime"}

pytestmark = pytest.mark.workflow


def _snakemake_object(wrapper: Path):
    for node in ast.walk(ast.parse(wrapper.read_text())):
        if isinstance(node, ast.Call) and getattr(node.func, "attr", "") == "loads":
            return pickle.loads(ast.literal_eval(node.args[0]))
    raise AssertionError(f"{wrapper}: no pickled snakemake object")


def _redirect(named, root: Path):
    """Point every path of a snakemake Namedlist (output or log) into ``root``; returns the pairs."""
    pairs = []
    for i, p in enumerate(list(named)):
        new = str(root / p)
        pairs.append((Path(p), Path(new)))
        named[i] = new
    for name, (i, end) in named._names.items():
        setattr(named, name, named[i] if end is None else named[i:end])
    return pairs


@pytest.fixture(scope="module")
def jobs(ci_run):
    """One recorded job per rule script: ``script file name -> snakemake object``."""
    out = {}
    for w in sorted((ci_run / "wrappers").glob("*.py")):
        obj = _snakemake_object(w)
        out.setdefault(w.name.split(".", 1)[1], obj)  # tmpXXXX.<script>.py
    return out


def test_every_script_was_run_by_the_workflow(jobs):
    assert sorted(jobs) == SCRIPTS


def _same(rule: str, old: Path, new: Path):
    assert new.exists() and new.stat().st_size > 0, f"{rule}: {new.name} not written"
    if rule in TIMED:
        if new.suffix == ".csv":
            assert pd.read_csv(new).shape == pd.read_csv(old).shape
        return
    if new.suffix == ".parquet":
        a, b = pd.read_parquet(old), pd.read_parquet(new)
        drop = [c for c in ("seconds_per_point",) if c in a.columns]
        pd.testing.assert_frame_equal(b.drop(columns=drop), a.drop(columns=drop), obj=f"{rule}: {new.name}")
    elif new.suffix == ".png":
        assert (matplotlib.image.imread(new) == matplotlib.image.imread(old)).all(), f"{rule}: {new.name} differs"
    elif new.suffix in (".csv", ".tex", ".html", ".json"):
        assert new.read_text() == old.read_text(), f"{rule}: {new.name} differs"


@pytest.mark.parametrize("script", SCRIPTS)
def test_script_reproduces_its_rule_outputs(script, jobs, ci_run, tmp_path, monkeypatch):
    obj = jobs[script]
    outputs = _redirect(obj.output, tmp_path / "out")
    logs = _redirect(obj.log, tmp_path / "log")
    for _, new in outputs + logs:  # Snakemake creates the directories of outputs and logs
        new.parent.mkdir(parents=True, exist_ok=True)
    for p in obj.input:  # inputs also beside the redirected outputs (the chapter's LaTeX reads its siblings)
        (tmp_path / "out" / p).parent.mkdir(parents=True, exist_ok=True)
        shutil.copy2(ci_run / p, tmp_path / "out" / p)
    monkeypatch.chdir(ci_run)
    runpy.run_path(str(ROOT / "scripts" / script), init_globals={"snakemake": obj}, run_name="__snakemake__")
    for old, new in outputs:
        _same(obj.rule, ci_run / old, new)
