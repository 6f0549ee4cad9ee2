"""The library's shape: the subpackages are the layers (import-linter's contract in pyproject.toml), no
import circle between modules (lazy imports included), no huge module or long function, and a cheap,
lazy top-level package that still offers every public name."""

import ast
import os
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "stereo_uq"
LINT_IMPORTS = shutil.which("lint-imports") or str(Path(sys.executable).with_name("lint-imports"))

#: The public names of stereo_uq (issue 26, item 6), every one importable from the top.
PUBLIC = ["PinholeCamera", "RectifiedStereo", "TwoViewRig", "rectify", "check_covariance", "moments",
          "MonteCarloMoments", "PROPAGATORS", "tune_allocator", "linearised", "unscented", "second_order", "cubature",
          "gauss_hermite", "read_calibration", "triangulate_with_uncertainty", "TriangulationResult",
          "pixel_covariance"]


def layers():
    """The contract's layers, highest first, each a list of sibling subpackages."""
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (contract,) = cfg["tool"]["importlinter"]["contracts"]
    return [[s.strip() for s in layer.split("|")] for layer in contract["layers"]]


def _lint(root: Path, env_src: Path) -> subprocess.CompletedProcess:
    env = dict(os.environ, PYTHONPATH=str(env_src))
    return subprocess.run([LINT_IMPORTS, "--config", str(root / "pyproject.toml"), "--no-cache"], cwd=root, env=env,
                          capture_output=True, text=True)


def test_the_layer_contract_is_kept():
    r = _lint(ROOT, ROOT / "src")
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-2000:]
    assert "1 kept, 0 broken" in r.stdout


@pytest.mark.parametrize("module, line", [
    ("geometry/camera.py", "def _f():\n    from stereo_uq.pipeline import store\n"),  # upward, lazily
    ("realdata/errors.py", "from stereo_uq.calibration import share\n"),  # one independent sibling into the other
    ("report/labels.py", "import stereo_uq.trust.curves\n"),
])
def test_the_contract_catches_a_forbidden_import(tmp_path, module, line):
    """The check itself: a copy of the package with one forbidden import fails lint-imports, naming it."""
    shutil.copytree(SRC, tmp_path / "src" / "stereo_uq", ignore=shutil.ignore_patterns("__pycache__", "data"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    target = tmp_path / "src" / "stereo_uq" / module
    target.write_text(target.read_text() + "\n" + line)
    r = _lint(tmp_path, tmp_path / "src")
    assert r.returncode != 0, r.stdout[-2000:]
    assert "stereo_uq." + module[:-3].replace("/", ".") in r.stdout


def test_every_subpackage_is_a_layer_and_every_module_sits_in_one():
    declared = {p for layer in layers() for p in layer}
    children = {p.name for p in SRC.iterdir() if p.is_dir() and (p / "__init__.py").exists()}
    children |= {p.stem for p in SRC.glob("*.py") if p.stem != "__init__"}
    assert children == declared


def _module_name(path: Path, src: Path = SRC) -> str:
    parts = path.relative_to(src.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(src=SRC):
    """module -> the stereo_uq modules it imports (at module level or inside functions)."""
    mods = {_module_name(p, src): p for p in src.rglob("*.py")}
    g = {m: set() for m in mods}
    for m, p in mods.items():
        for node in ast.walk(ast.parse(p.read_text())):
            targets = []
            if isinstance(node, ast.ImportFrom) and node.module and node.module.startswith("stereo_uq"):
                targets = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
            elif isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            g[m].update(t for t in targets if t in mods and t != m and mods[t].name != "__init__.py")
    return g


def find_cycle(g) -> list | None:
    """An import circle of the graph, as a path, or None."""
    state = {}

    def visit(m, path):
        state[m] = "open"
        for d in sorted(g[m]):
            if state.get(d) == "open":
                return path + [d]
            if d not in state and (found := visit(d, path + [d])):
                return found
        state[m] = "done"
        return None

    for m in sorted(g):
        if m not in state and (found := visit(m, [m])):
            return found
    return None


def test_no_import_cycle():
    assert find_cycle(import_graph()) is None


def test_the_cycle_check_finds_a_lazy_cycle(tmp_path):
    pkg = tmp_path / "stereo_uq"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from stereo_uq.b import x\n")
    (pkg / "b.py").write_text("def f():\n    from stereo_uq.a import y\n")
    assert find_cycle(import_graph(pkg)) == ["stereo_uq.a", "stereo_uq.b", "stereo_uq.a"]


def test_no_module_is_huge():
    sizes = {str(p.relative_to(SRC)): len(p.read_text().splitlines()) for p in SRC.rglob("*.py")}
    assert max(sizes.values()) <= 410, sorted(sizes.items(), key=lambda kv: -kv[1])[:3]


def function_lengths(src=SRC):
    """(code lines after the docstring, module, function) of every function of the library."""
    out = []
    for p in src.rglob("*.py"):
        for n in ast.walk(ast.parse(p.read_text())):
            if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef)):
                body = n.body
                doc = isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant) and len(body) > 1
                out.append((n.end_lineno - body[1 if doc else 0].lineno + 1, str(p.relative_to(src)), n.name))
    return out


def test_no_library_function_is_long():
    long = sorted((f for f in function_lengths() if f[0] > 60), reverse=True)
    assert not long, long


def test_montecarlo_re_exports_every_name_of_blockstats():
    from stereo_uq.groundtruth import blockstats, montecarlo

    assert set(blockstats.__all__) <= set(montecarlo.__all__)
    assert all(getattr(montecarlo, n) is getattr(blockstats, n) for n in blockstats.__all__)


def test_every_module_imports():
    import importlib

    for p in SRC.rglob("*.py"):
        if p.name != "__main__.py":  # importing it runs the CLI
            importlib.import_module(_module_name(p))


def test_the_public_names_import_from_the_top_and_the_top_is_lazy():
    import stereo_uq

    for name in PUBLIC:
        assert name in stereo_uq.__all__, name
        assert getattr(stereo_uq, name) is not None
    code = "import sys, stereo_uq; print(sorted(m for m in ('numpy', 'pandas', 'scipy', 'matplotlib') if m in sys.modules))"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout.strip()
    assert out == "[]", out


def test_the_architecture_doc_lists_every_module_in_its_layer():
    """docs/architecture.md's module map is the contract's: every module, under its own layer's heading."""
    doc = (ROOT / "docs" / "architecture.md").read_text()
    section = doc.split("## Module map", 1)[1]
    heads = {}
    current = None
    for line in section.splitlines():
        if line.startswith("### "):
            current = line[4:].strip().strip("`")
        elif line.startswith("- `stereo_uq.") and current:
            heads[line.split("`")[1]] = current
    expected = {}
    for p in SRC.rglob("*.py"):
        name = _module_name(p)
        if name == "stereo_uq" or p.name == "__init__.py":
            continue
        expected[name] = name.split(".")[1]
    assert heads == expected, "docs/architecture.md is stale: run python docs/module_map.py"
