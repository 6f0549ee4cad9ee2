"""Rewrite the "Module map" section of docs/architecture.md from the code: every module under its layer, in
the order of the import-linter contract in pyproject.toml, with the first paragraph of its docstring.

Run: python docs/module_map.py   (tests/test_architecture.py fails while the page and the code disagree)
"""

import ast
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SRC = ROOT / "src" / "stereo_uq"
DOC = ROOT / "docs" / "architecture.md"


def _summary(path: Path) -> str:
    doc = ast.get_docstring(ast.parse(path.read_text())) or ""
    return " ".join(doc.strip().split("\n\n")[0].split())


def module_map() -> str:
    cfg = tomllib.loads((ROOT / "pyproject.toml").read_text())
    (contract,) = cfg["tool"]["importlinter"]["contracts"]
    out = []
    for layer in reversed(contract["layers"]):
        for pkg in (p.strip() for p in layer.split("|")):
            out.append(f"### `{pkg}`\n")
            path = SRC / pkg
            if path.is_dir():
                out.append(_summary(path / "__init__.py") + "\n")
                out += [f"- `stereo_uq.{pkg}.{p.stem}`: {_summary(p)}" for p in sorted(path.glob("*.py"))
                        if p.name != "__init__.py"]
            else:
                out.append(f"- `stereo_uq.{pkg}`: {_summary(SRC / f'{pkg}.py')}")
            out.append("")
    return "\n".join(out).rstrip() + "\n"


if __name__ == "__main__":
    head = DOC.read_text().split("## Module map", 1)[0]
    DOC.write_text(head + "## Module map\n\n" + module_map())
