"""The library's shape: modules import downwards only (no cycle, lazy imports included), none is huge."""

import ast
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "stereo_uq"


def _graph():
    mods = {p.stem: p for p in SRC.glob("*.py")}
    g = {m: set() for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                names = [node.module.split(".")[0]] if node.module else [a.name for a in node.names]
                g[m].update(n for n in names if n in mods and n != m)
    return g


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
    assert "metrics" not in g["montecarlo"]  # the cycle that sample_diagnostics once made


def test_no_module_is_huge():
    sizes = {p.name: len(p.read_text().splitlines()) for p in SRC.glob("*.py")}
    assert max(sizes.values()) <= 410, sorted(sizes.items(), key=lambda kv: -kv[1])[:3]


def test_montecarlo_re_exports_every_name_of_blockstats():
    from stereo_uq import blockstats, montecarlo

    assert set(blockstats.__all__) <= set(montecarlo.__all__)
    assert all(getattr(montecarlo, n) is getattr(blockstats, n) for n in blockstats.__all__)
