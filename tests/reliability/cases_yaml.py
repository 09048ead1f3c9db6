"""Corpus cases of the YAML files users write: skeleton topologies (``srbp topology FILE``).

The workflow's configuration files are read with the same strict loader
(:func:`srbp.io.yamlfile.check_yaml_files`). See :mod:`tests.reliability.corpus`.
"""

from __future__ import annotations

from pathlib import Path

import yaml

from srbp.topology import load
from tests.reliability.corpus import Format, Where, case


def build(scratch: Path) -> Path:
    """A valid topology file: the built-in kinect15 under another name."""
    data = load("kinect15").to_dict()
    data["name"] = "my_skeleton"
    path = scratch / "my_skeleton.yaml"
    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


TOPOLOGY = Format("topology-yaml", build, lambda root, out: ["topology", str(root)])


@case(TOPOLOGY, "duplicate-key", r"duplicate key 'name' \(first at line 1\)")
def _(path: Path) -> Where:
    lines = [*path.read_text().splitlines(), "name: other"]
    path.write_text("\n".join(lines) + "\n")
    return Where(path, len(lines))


@case(TOPOLOGY, "syntax-error", r"not valid YAML: ")
def _(path: Path) -> Where:
    lines = path.read_text().splitlines()
    lines.insert(2, "bad: value: other")
    path.write_text("\n".join(lines) + "\n")
    return Where(path, 3)


@case(TOPOLOGY, "not-utf8", r"not a UTF-8 text file")
def _(path: Path) -> Where:
    path.write_bytes(b"name: \xff\xfe\n")
    return Where(path)
