"""Every test under tests/workflow/ runs snakemake end to end (or the rule scripts on its outputs): the
``workflow`` marker, so that ``pytest -m "not workflow"`` is the fast tier."""

from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent


def pytest_collection_modifyitems(config, items):
    for item in items:
        if HERE in Path(item.path).resolve().parents:
            item.add_marker(pytest.mark.workflow)
