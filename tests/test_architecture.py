"""The library's shape: modules import downwards only (no cycle, lazy imports included), by the layer
map of the package docstring; none is huge."""

import ast
import re
from pathlib import Path

import pytest

SRC = Path(__file__).resolve().parents[1] / "src" / "stereo_uq"

#: The layer map (the package docstring states the same): a module may import from its own layer and
#: from earlier ones.
LAYERS = {
    "core": ["checks", "cholesky", "numdiff", "perf"],
    "geometry and noise": ["camera", "stereo", "twoview", "models", "calibration", "noise", "estimand", "density",
                           "stereodata", "matching"],
    "propagation": ["propagate", "methods", "calibration_uq"],
    "ground truth": ["blockstats", "blocks", "montecarlo", "variance_reduction", "adaptive", "reference", "settings"],
    "evaluation": ["metrics", "diagnostics", "regime", "realnoise", "rigstudy"],
    "pipeline": ["io", "frames", "scenes", "assess", "pipeline", "sweeps", "curves", "configcheck", "joblog",
                 "realdata"],
    "reporting": ["labels", "numfmt", "plotting", "tables", "setuptable", "chapter", "illustrate", "realreport"],
    "apps": ["advise", "advisereport", "noisecli", "uncertainty", "__main__"],
}
RANK = {m: r for r, mods in enumerate(LAYERS.values()) for m in mods}


def _graph(src=SRC):
    mods = {p.stem: p for p in src.glob("*.py")}
    g = {m: set() for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                names = [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
                g[m].update(n for n in names if n in mods and n != m)
    return g


def _upward(g):
    return sorted((m, d) for m, deps in g.items() if m != "__init__" for d in deps if RANK[d] > RANK[m])


def test_every_module_has_a_layer_and_the_docstring_states_the_map():
    mods = {p.stem for p in SRC.glob("*.py")} - {"__init__"}
    assert mods == set(RANK), (sorted(mods - set(RANK)), sorted(set(RANK) - mods))
    doc = (SRC / "__init__.py").read_text().split('"""')[1]
    for r, (layer, members) in enumerate(LAYERS.items(), start=1):
        item = re.search(rf"^{r}\. {layer}:(.*?)(?=^\d\. |\Z)", doc, flags=re.S | re.M)
        assert item, f"layer {r} ({layer}) missing from the package docstring"
        assert set(re.findall(r"stereo_uq\.(\w+)", item.group(1))) == set(members), layer


def test_no_module_imports_from_a_later_layer():
    assert _upward(_graph()) == []


def test_the_layer_test_catches_an_upward_import(tmp_path):
    """The check itself: a geometry module that imports the pipeline is reported."""
    for m in RANK:
        (tmp_path / f"{m}.py").write_text("")
    (tmp_path / "stereo.py").write_text("from .pipeline import mc_shard\n\ndef f():\n    from . import plotting\n")
    assert _upward(_graph(tmp_path)) == [("stereo", "pipeline"), ("stereo", "plotting")]


def test_no_import_cycle():
    g = _graph()
    state = {}

    def visit(m, path):
        state[m] = "open"
        for d in g[m]:
            assert state.get(d) != "open", f"import cycle: {' -> '.join(path + [d])}"
            if d not in state:
                visit(d, path + [d])
        state[m] = "done"

    for m in g:
        if m not in state:
            visit(m, [m])


def test_no_module_is_huge():
    sizes = {p.name: len(p.read_text().splitlines()) for p in SRC.glob("*.py")}
    assert max(sizes.values()) <= 410, sorted(sizes.items(), key=lambda kv: -kv[1])[:3]


def test_montecarlo_re_exports_every_name_of_blockstats():
    from stereo_uq import blockstats, montecarlo

    assert set(blockstats.__all__) <= set(montecarlo.__all__)
    assert all(getattr(montecarlo, n) is getattr(blockstats, n) for n in blockstats.__all__)


@pytest.mark.parametrize("layer", list(LAYERS))
def test_each_layer_imports(layer):
    import importlib

    for m in LAYERS[layer]:
        if m != "__main__":  # importing it runs the CLI
            importlib.import_module(f"stereo_uq.{m}")
