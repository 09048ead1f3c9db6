"""config/README.md names every configuration key: the schema's and every dataset kind's."""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path

import yaml

from srbp.datasets.registry import KINDS, kind_of

REPO = Path(__file__).resolve().parents[2]
SCHEMA = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())


def keys(schema: dict, prefix: str = "") -> Iterator[str]:
    """Dotted key paths of a JSON schema; ``<name>`` for the keys of a free-form mapping."""
    for name, sub in (schema.get("properties") or {}).items():
        path = f"{prefix}{name}"
        yield path
        yield from keys(sub, f"{path}.")
    extra = schema.get("additionalProperties")
    if isinstance(extra, dict) and extra.get("properties"):
        yield from keys(extra, f"{prefix}<name>.")


def test_every_schema_key_and_kind_setting_is_documented() -> None:
    text = (REPO / "config" / "README.md").read_text()
    documented = {line.split("`")[1] for line in text.splitlines()
                  if line.startswith("| `")}
    expected = set(keys(SCHEMA))
    for name in KINDS:
        expected |= {f"datasets.<name>.{k}" for k in kind_of(name).schema()["properties"]}
        assert f"Kind `{name}`" in text, name
    assert expected - documented == set(), "keys missing from config/README.md"
    assert documented - expected == set(), "config/README.md names keys the schema lacks"


def test_the_walk_sees_nested_and_free_form_keys() -> None:
    found = set(keys(SCHEMA))
    assert {"results", "sweeps.step_feature_set", "features.<name>.velocity",
            "representations.<name>.weights", "report.figure3_representations"} <= found
