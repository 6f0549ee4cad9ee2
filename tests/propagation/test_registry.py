"""The method registry is the one home of the methods' vocabulary."""

import ast
from pathlib import Path

import pytest

from stereo_uq.propagation.propagators import PROPAGATORS
from stereo_uq.propagation.registry import COST_ORDER, METHODS, REGISTRY, SIGMA_POINT_METHODS, method_info

ROOT = Path(__file__).resolve().parents[2]


def test_the_registry_holds_every_propagator_and_the_cost_order_is_its_ranks():
    assert set(METHODS) == set(PROPAGATORS) | {"inverse_depth"}
    assert list(COST_ORDER) == sorted((m for m in METHODS if REGISTRY[m].cost_rank is not None),
                                      key=lambda m: REGISTRY[m].cost_rank)
    assert "inverse_depth" not in COST_ORDER and COST_ORDER[0] == "linearised"
    assert set(SIGMA_POINT_METHODS) == {"unscented", "cubature", "gauss_hermite"}
    # labels are unique, so no table or legend shows two methods under one name
    for field in ("label", "legend", "abbrev", "macro", "colour", "marker"):
        values = [getattr(m, field) for m in REGISTRY.values()]
        assert len(set(values)) == len(values), field


def test_an_unknown_method_is_named():
    with pytest.raises(ValueError, match="'ekf'"):
        method_info("ekf")
    assert method_info("monte_carlo").label == "Monte Carlo"


#: ``__all__`` names the propagator functions; PROPAGATORS maps each name to its function (the code, not the
#: vocabulary); REAL_METHODS is the real-data stage's choice of three methods and the reference
EXEMPT = {"__all__", "PROPAGATORS", "REAL_METHODS"}


def _method_literals(path: Path):
    """Dict or tuple/list literals in a file that name three or more methods (a second registry)."""
    found = []
    tree = ast.parse(path.read_text())
    exempt = {id(n.value) for n in ast.walk(tree) if isinstance(n, ast.Assign)
              and any(isinstance(t, ast.Name) and t.id in EXEMPT for t in n.targets)}
    for node in ast.walk(tree):
        if id(node) in exempt:
            continue
        keys = []
        if isinstance(node, ast.Dict):
            keys = node.keys
        elif isinstance(node, (ast.Tuple, ast.List, ast.Set)):
            keys = node.elts
        names = {k.value for k in keys if isinstance(k, ast.Constant) and k.value in REGISTRY}
        if len(names) >= 3:
            found.append((path.name, node.lineno))
    return found


def test_no_other_module_or_script_lists_the_methods():
    files = [p for p in (ROOT / "src" / "stereo_uq").rglob("*.py") if p.name != "registry.py"]
    files += list((ROOT / "scripts").glob("*.py"))
    assert [f for p in files for f in _method_literals(p)] == []


def test_the_literal_check_finds_a_second_registry(tmp_path):
    p = tmp_path / "x.py"
    p.write_text('LABELS = {"linearised": "EKF", "unscented": "UKF", "cubature": "CKF"}\n')
    assert _method_literals(p) == [("x.py", 1)]


def test_the_configurable_methods_are_the_methods_with_a_section_in_the_schema():
    """The workflow passes ``methods.<name>`` to the methods the registry marks configurable; the schema's sections
    of ``methods`` are exactly those (a method given a section the registry ignores would silently get none)."""
    from pathlib import Path

    import yaml

    from stereo_uq.propagation.registry import REGISTRY

    schema = yaml.safe_load((Path(__file__).resolve().parents[2] / "workflow/schemas/config.schema.yaml").read_text())
    sections = set(schema["properties"]["methods"]["properties"]) & set(REGISTRY)
    assert sections == {n for n, m in REGISTRY.items() if m.configurable} == {"unscented", "gauss_hermite"}
