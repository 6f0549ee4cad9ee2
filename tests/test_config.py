"""Every config file validates against the schema and passes the fail-fast checks."""

from pathlib import Path

import pytest
import yaml
from snakemake.utils import validate

from stereo_uq.configcheck import check_config

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = ROOT / "workflow" / "schemas" / "config.schema.yaml"


@pytest.mark.parametrize("path", sorted((ROOT / "config").glob("*.yaml")), ids=lambda p: p.name)
def test_config_files_are_valid(path):
    cfg = yaml.safe_load(path.read_text())
    validate(cfg, str(SCHEMA))  # fills defaults
    scenes = check_config(cfg)
    assert set(scenes) == set(cfg["scenarios"])
    assert all(len(s) > 0 for s in scenes.values())


def test_every_schema_key_is_documented():
    schema = yaml.safe_load(SCHEMA.read_text())

    def walk(node, path):
        for key, sub in node.get("properties", {}).items():
            assert "description" in sub, f"{path}{key} has no description"
            if sub.get("type") == "object" and "properties" in sub:
                assert sub.get("additionalProperties") is False, f"{path}{key} allows unknown keys"
                walk(sub, f"{path}{key}.")
            elif "type" in sub and sub["type"] != "object" and path.count(".") < 2 and "default" not in sub:
                assert path.startswith("scenarios") or key in ("description",), f"{path}{key} has no default"

    assert schema["additionalProperties"] is False
    walk(schema, "")
