"""Which library code a rule script runs: its import closure, hashed, so that a change of it reruns the rule."""

import shutil
from pathlib import Path

import pytest

from stereo_uq.core import sourcehash as sh

ROOT = Path(__file__).resolve().parents[2]


@pytest.fixture
def tree(tmp_path):
    """A copy of the package and the scripts, to edit."""
    shutil.copytree(sh.package_root(), tmp_path / "stereo_uq", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "scripts", tmp_path / "scripts")
    return tmp_path


def _names(files, root):
    return {str(p.relative_to(root)) for p in files}


def test_the_closure_follows_relative_imports_stubs_and_imports_inside_functions(tree):
    root = tree / "stereo_uq"
    shard = _names(sh.import_closure(tree / "scripts/montecarlo_shard.py", root), root)
    assert {"pipeline/montecarlo_stage.py", "groundtruth/montecarlo.py", "core/cholesky.py",
            "__init__.py", "pipeline/__init__.py"} <= shard
    assert "propagation/propagators.py" not in shard  # a shard draws samples; it runs no propagator
    merge = _names(sh.import_closure(tree / "scripts/montecarlo_merge.py", root), root)
    assert "propagation/propagators.py" in merge  # the control variate's Taylor moments
    # `from stereo_uq import X` runs the module the lazy stub takes X from, and the stub itself
    (tree / "scripts/probe.py").write_text("def f():\n    from stereo_uq import edge_distance\n")
    probe = _names(sh.import_closure(tree / "scripts/probe.py", root), root)
    assert {"__init__.py", "realdata/edges.py"} <= probe and "uncertainty.py" not in probe


def test_an_edit_changes_the_hash_of_exactly_the_scripts_that_run_the_edited_module(tree):
    root = tree / "stereo_uq"
    scripts = sorted((tree / "scripts").glob("*.py"))
    before = {s.name: sh.code_sha256(s, root=root) for s in scripts}
    target = root / "propagation" / "propagators.py"
    target.write_text(target.read_text() + "\n# an edit\n")
    sh._file_digest.cache_clear()
    after = {s.name: sh.code_sha256(s, root=root) for s in scripts}
    changed = {n for n in before if before[n] != after[n]}
    runs = {s.name for s in scripts if target in sh.import_closure(s, root)}
    assert changed == runs and "propagate.py" in runs and "scenes.py" not in runs
    assert "montecarlo_shard.py" not in runs
    # the shipped curves are data of the code that reads them
    data = root / "trust" / "data" / "regime_curves.parquet"
    data.write_bytes(data.read_bytes() + b"\0")
    sh._file_digest.cache_clear()
    merged = sh.code_sha256(tree / "scripts/regime_curves_merge.py", root=root)
    assert merged != after["regime_curves_merge.py"]
    assert sh.code_sha256(tree / "scripts/scenes.py", root=root) == after["scenes.py"]


def test_the_source_hash_covers_every_source_and_data_file():
    files = {p.relative_to(sh.package_root()).as_posix() for p in sh.source_files()}
    assert {"__init__.py", "__init__.pyi", "core/sourcehash.py", "trust/data/regime_curves.parquet"} <= files
    assert not any("__pycache__" in f for f in files)
    assert len(sh.source_sha256()) == 64
