"""One YAML loader for every YAML text srbp reads, refusing alias bombs (:mod:`srbp.io.yamlfile`).

A "billion laughs" bomb (1.5 kB of nested aliases) in each kind of file fails at once, with one
line naming the file; anchors and aliases of ordinary size still work.
"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from srbp.cliutil import parse_spec
from srbp.errors import ConfigError, TopologyError
from srbp.io.yamlfile import MAX_ALIAS_NODES, check_yaml_files, load_yaml, parse_yaml
from srbp.topology import load as load_topology
from srbp.topology_map import load_map
from tests.reliability.cases_yaml import billion_laughs

BOMB = r"YAML aliases expand to more than 10000 nodes \(an alias bomb\?\)"


def _fast(fn, *args):
    """``fn(*args)`` must raise within a second or two (the bombs took minutes and GB)."""
    t0 = time.perf_counter()
    with pytest.raises((ConfigError, TopologyError)) as info:
        fn(*args)
    assert time.perf_counter() - t0 < 2.0
    assert "\n" not in str(info.value)
    return str(info.value)


def test_the_bomb_is_small() -> None:
    assert len(billion_laughs()) < 1600


def test_bomb_in_a_configuration_file(tmp_path: Path) -> None:
    path = tmp_path / "config.yaml"
    path.write_text("results: results\n" + billion_laughs())
    msg = _fast(load_yaml, path)
    assert msg.startswith(f"{path}: ") and "alias bomb" in msg
    t0 = time.perf_counter()
    with pytest.raises(SystemExit) as info:  # the root Snakefile's check: one line, exit 1
        check_yaml_files([path])
    assert time.perf_counter() - t0 < 2.0
    assert str(info.value).startswith(f"{path}: YAML aliases expand")


def test_bomb_in_a_topology_file(tmp_path: Path) -> None:
    path = tmp_path / "my_skeleton.yaml"
    path.write_text("name: my_skeleton\n" + billion_laughs())
    msg = _fast(load_topology, path)
    assert msg.startswith(f"{path}: YAML aliases expand")


def test_bomb_in_a_topology_map_file(tmp_path: Path) -> None:
    path = tmp_path / "my_map.yaml"
    path.write_text("source: kinect25\ntarget: kinect15\n" + billion_laughs())
    msg = _fast(load_map, "kinect25", path)
    assert msg.startswith(f"{path}: YAML aliases expand")


@pytest.mark.parametrize("option", ["--spec", "--capture-spec"])
def test_bomb_in_a_spec_text(option: str) -> None:
    msg = _fast(parse_spec, [billion_laughs()], option)
    assert msg.startswith(f"{option} ") and "alias bomb" in msg


def test_bomb_of_mappings_and_of_merge_keys() -> None:
    maps = ["m0: &m0 {" + ", ".join(f"k{i}: x" for i in range(9)) + "}"]
    maps += [f"m{k}: &m{k} {{" + ", ".join(f"k{i}: *m{k - 1}" for i in range(9)) + "}"
             for k in range(1, 9)]
    with pytest.raises(ConfigError, match=f"^f.yaml: {BOMB}$"):
        parse_yaml("\n".join(maps), "f.yaml")
    merges = ["b0: &b0 {" + ", ".join(f"k{i}: x" for i in range(9)) + "}"]
    merges += [f"b{k}: &b{k} {{<<: [{', '.join([f'*b{k - 1}'] * 9)}]}}" for k in range(1, 9)]
    with pytest.raises(ConfigError, match=BOMB):
        parse_yaml("\n".join(merges), "f.yaml")


def test_recursive_alias_is_refused() -> None:
    with pytest.raises(ConfigError, match=r"^f\.yaml:2: a YAML alias refers to a node that "
                       "contains it$"):
        parse_yaml("a: 1\nb: &b [x, *b]\n", "f.yaml")


def test_ordinary_anchors_still_work() -> None:
    base = "base: &base {" + ", ".join(f"k{i}: {i}" for i in range(20)) + "}\n"
    uses = "".join(f"d{k}: {{<<: *base, own: {k}}}\n" for k in range(100))  # 100 x 41 nodes
    data = parse_yaml(base + uses, "f.yaml")
    assert data["d99"]["k19"] == 19 and data["d99"]["own"] == 99
    assert MAX_ALIAS_NODES > 100 * 41
    no_alias = "items:\n" + "".join(f"  - {{a: {k}, b: [{k}, {k}]}}\n" for k in range(5000))
    assert len(parse_yaml(no_alias, "big.yaml")["items"]) == 5000  # no limit without aliases


def test_duplicate_keys_and_syntax_errors_still_name_the_line() -> None:
    with pytest.raises(ConfigError, match=r"^f\.yaml:3: duplicate key 'a' \(first at line 1\)$"):
        parse_yaml("a: 1\nb: 2\na: 3\n", "f.yaml")
    with pytest.raises(ConfigError, match=r"^f\.yaml:1:\d+: not valid YAML: "):
        parse_yaml("a: b: c\n", "f.yaml")


@pytest.mark.slow  # left out by tasks.py test --quick (seconds each)
def test_bomb_in_a_configfile_given_to_snakemake(tmp_path: Path) -> None:
    """The root Snakefile's check refuses a bomb of lists in ``--configfile`` in one line,
    before jsonschema (which spent minutes formatting the expanded value). A bomb of nested
    mappings is expanded by Snakemake's own config merge before any srbp code runs: see
    :func:`srbp.io.yamlfile.check_yaml_files`."""
    import shutil
    import subprocess
    import sys

    repo = Path(__file__).resolve().parents[2]
    work = tmp_path / "work"
    (work / "config").mkdir(parents=True)
    shutil.copy(repo / "config" / "config.yaml", work / "config" / "config.yaml")
    bomb = work / "bomb.yaml"
    bomb.write_text("threads: 1\n" + billion_laughs())
    snakemake = Path(sys.executable).parent / "snakemake"
    res = subprocess.run([str(snakemake) if snakemake.exists() else "snakemake", "-s",
                          str(repo / "Snakefile"), "--directory", str(work), "--cores", "1",
                          "-n", "--configfile", str(work / "config" / "config.yaml"),
                          str(bomb)], capture_output=True, text=True, timeout=120)
    assert res.returncode == 1
    lines = [ln for ln in (res.stdout + res.stderr).splitlines() if "bomb.yaml" in ln]
    assert lines == [f"{bomb}: YAML aliases expand to more than 10000 nodes (an alias bomb?)"]
    assert "Traceback" not in res.stdout + res.stderr


def test_bomb_in_a_configfile_given_to_srbp_run(tmp_path: Path) -> None:
    """The scheduled command reads every config file with the bounded loader before Snakemake:
    a bomb of nested mappings (which hangs Snakemake's own merge) is one line, exit 2."""
    bomb = tmp_path / "bomb.yaml"
    bomb.write_text("a: &a {x: 1, y: 1}\n" + "".join(
        f"{chr(98 + k)}: &{chr(98 + k)} {{x: *{chr(97 + k)}, y: *{chr(97 + k)}}}\n"
        for k in range(24)))
    t0 = time.perf_counter()
    res = subprocess.run([sys.executable, "-m", "srbp.cli", "run", "--snakemake", "/bin/false",
                          "--cores", "1", "--configfile", str(bomb)], capture_output=True,
                         text=True, timeout=60, cwd=tmp_path)
    assert time.perf_counter() - t0 < 20
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith(f"srbp run: error: {bomb}: "), res.stderr
    assert "alias bomb" in lines[0]
