"""Corpus cases of the YAML files users write: skeleton topologies (``srbp topology FILE``)
and configuration files (``srbp groups --config FILE``).

The workflow's configuration files, topology maps and ``--spec`` texts are read with the same
strict loader (:mod:`srbp.io.yamlfile`; ``tests/io/test_yamlfile.py`` has a bomb in each kind).
See :mod:`tests.reliability.corpus`.
"""

from __future__ import annotations

import os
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


def billion_laughs(levels: int = 9, width: int = 9) -> str:
    """The "billion laughs" alias bomb: 1.5 kB of YAML standing for 9**9 strings."""
    lines = [f"a0: &a0 [{', '.join(['lol'] * width)}]"]
    for k in range(1, levels):
        lines.append(f"a{k}: &a{k} [{', '.join([f'*a{k - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


@case(TOPOLOGY, "alias-bomb", r"YAML aliases expand to more than 10000 nodes \(an alias bomb\?\)")
def _(path: Path) -> Where:
    path.write_text(billion_laughs())
    return Where(path)


@case(TOPOLOGY, "alias-bomb-of-mappings", r"YAML aliases expand to more than 10000 nodes")
def _(path: Path) -> Where:
    lines = ["m0: &m0 {" + ", ".join(f"k{i}: lol" for i in range(9)) + "}"]
    lines += [f"m{k}: &m{k} {{" + ", ".join(f"k{i}: *m{k - 1}" for i in range(9)) + "}"
              for k in range(1, 9)]
    path.write_text("\n".join(lines) + "\n")
    return Where(path)


@case(TOPOLOGY, "recursive-alias", r"a YAML alias refers to a node that contains it")
def _(path: Path) -> Where:
    path.write_text("name: x\nbones: &b [a, *b]\n")
    return Where(path, 2)


@case(TOPOLOGY, "fifo", r"cannot read topology file: not a regular file \(a FIFO")
def _(path: Path) -> Where:
    path.unlink()
    os.mkfifo(path)  # nobody writes it: reading it would wait for ever
    return Where(path)


def build_config(scratch: Path) -> Path:
    """A valid configuration file with one synthetic dataset of two groups."""
    path = scratch / "config.yaml"
    path.write_text("datasets:\n  synthetic:\n    n_sets: 2\n")
    return path


CONFIG = Format("config-yaml", build_config,
                lambda root, out: ["groups", "--dataset", "synthetic", "--config", str(root)])


@case(CONFIG, "alias-bomb", r"YAML aliases expand to more than 10000 nodes")
def _(path: Path) -> Where:
    path.write_text(path.read_text() + billion_laughs())
    return Where(path)


@case(CONFIG, "duplicate-key", r"duplicate key 'datasets' \(first at line 1\)")
def _(path: Path) -> Where:
    path.write_text(path.read_text() + "datasets: {}\n")
    return Where(path, 4)


@case(CONFIG, "fifo", r"cannot read configuration file: not a regular file \(a FIFO")
def _(path: Path) -> Where:
    path.unlink()
    os.mkfifo(path)
    return Where(path)
