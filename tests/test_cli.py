"""The ``srbp`` command: help, ingest of one real set, and clean failures on bad input."""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
from pathlib import Path

import duckdb
import polars as pl
import pyarrow.parquet as pq
import pytest
import yaml

from srbp.io.parquet import column_descriptions, read_metadata

SRBP = [sys.executable, "-m", "srbp.cli"]


def _run(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run([*SRBP, *args], capture_output=True, text=True)


def test_help_lists_subcommands() -> None:
    out = _run("--help")
    assert out.returncode == 0
    for cmd in ("ingest", "index", "groups", "topology"):
        assert cmd in out.stdout


def test_ingest_one_real_set(tmp_path: Path, sbu_root: Path) -> None:
    out = tmp_path / "frames" / "s01s02.parquet"
    spec = json.dumps({"root": str(sbu_root)})
    res = _run("ingest", "--dataset", "sbu", "--spec", spec, "--group", "s01s02",
               "--out", str(out))
    assert res.returncode == 0, res.stderr
    summary = json.loads(res.stdout)
    assert summary["sequences"] == 15
    meta = read_metadata(out)
    assert meta["kind"] == "frames" and meta["topology"]["name"] == "kinect15"
    assert meta["units"]["x"] == "m"
    assert "metres" in column_descriptions(out)["x"]
    table = pq.read_table(out)
    assert table.num_rows == summary["frames"] * 2 * 15
    df = pl.read_parquet(out)
    assert df["person"].unique().sort().to_list() == ["A", "B"]
    query = f"select count(distinct sequence_id) from read_parquet('{out}')"
    assert duckdb.sql(query).fetchall() == [(15,)]
    index = tmp_path / "index.parquet"
    res = _run("index", "--dataset", "sbu", "--spec", spec, "--frames", str(out), "--out",
               str(index))
    assert res.returncode == 0, res.stderr
    idx = pq.read_table(index).to_pandas()
    assert len(idx) == 15 and set(idx["fold"]) == {1}


def test_bad_input_exits_2_names_file_and_line_and_writes_nothing(
    tmp_path: Path, mini_release: Path
) -> None:
    bad = mini_release / "s01s02" / "04" / "001" / "skeleton_pos.txt"
    lines = bad.read_text().splitlines()
    lines[2] = lines[2].replace(",", ";", 3)
    bad.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out" / "s01s02.parquet"
    res = _run("ingest", "--dataset", "sbu", "--spec", json.dumps({"root": str(mini_release)}),
               "--group", "s01s02", "--out", str(out))
    assert res.returncode == 2
    assert f"{bad}:3: expected 91 comma-separated values" in res.stderr
    assert "Traceback" not in res.stderr
    assert not out.exists()
    assert not out.parent.exists() or not any(out.parent.iterdir())  # no temporary left over


def test_input_error_is_one_line_exit_2_without_traceback(tmp_path: Path) -> None:
    """An :class:`srbp.errors.InputError` (here: captures of 15 joints written on a topology of
    31) is printed as one line naming what is wrong, exit status 2, nothing written."""
    out = tmp_path / "frames" / "p01p02.parquet"
    res = _run("ingest", "--dataset", "synthetic", "--spec", "n_sets=1", "--group", "p01p02",
               "--topology", "cmu31_mb", "--out", str(out))
    assert res.returncode == 2
    assert res.stderr.strip().splitlines() == [
        "srbp ingest: error: synthetic/p01p02/01/001: 15 joints, topology cmu31_mb has 31"]
    assert "Traceback" not in res.stderr
    assert not out.exists()


def test_parser_imports_no_heavy_module() -> None:
    """Every job starts a process: building the parser must not pull in the numeric stack."""
    code = (
        "import sys; from srbp.cli import build_parser; build_parser('ingest'); "
        "heavy = [m for m in ('sklearn', 'dask', 'numba', 'scipy', 'matplotlib') "
        "if m in sys.modules]; print(','.join(heavy))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


@pytest.mark.parametrize(
    ("modules", "absent"),
    [
        ("srbp.dtw.store, srbp.report.command, srbp.report.figure3_command",
         ("numba", "sklearn", "distributed")),
        ("srbp.evaluate.select_command", ("sklearn", "numba")),
        ("srbp.dtw.tiles", ("sklearn", "distributed", "pandas")),
    ],
)
def test_stage_modules_do_not_load_what_they_do_not_use(modules: str, absent: tuple) -> None:
    """Matrix readers skip numba, select and report skip scikit-learn, DTW jobs skip pandas
    and distributed (each costs 0.2-1 s per job)."""
    code = (
        f"import sys; import {modules}; "
        f"print(','.join(m for m in {absent!r} if m in sys.modules))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""


def test_stage_help_lists_its_options() -> None:
    for stage, option in (("features", "--frames"), ("dtw", "--features")):
        out = _run(stage, "--help")
        assert out.returncode == 0 and option in out.stdout


def test_missing_input_file_is_one_clear_line(tmp_path: Path) -> None:
    missing = tmp_path / "nope.parquet"
    res = _run("evaluate", "--index", str(missing), "--matrix", str(tmp_path), "--name", "x",
               "--out-predictions", str(tmp_path / "p.parquet"),
               "--out-metrics", str(tmp_path / "m.json"))
    assert res.returncode == 2
    assert f"{missing}: no such file or folder" in res.stderr
    assert "Traceback" not in res.stderr


ALL_COMMANDS = ("ingest", "index", "groups", "topology", "features", "dtw", "dtw-folds",
                "evaluate", "select", "report", "figure3", "show", "summary")


@pytest.mark.parametrize("command", ALL_COMMANDS)
def test_every_subcommand_describes_itself_in_plain_text(command: str) -> None:
    from srbp.cli import build_parser

    parser, _ = build_parser(command)
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    p = sub.choices[command]
    assert p.description and len(p.description) > 40, command
    text = p.format_help()
    for markup in ("``", ":func:", ":mod:", ":class:", "::\n", "see the module docstring"):
        assert markup not in text, (command, markup)


def test_spec_takes_json_yaml_and_key_value() -> None:
    from srbp.cliutil import parse_spec
    from srbp.errors import ConfigError

    want = {"root": "/data/sbu", "folds": {"s08s01": 3}, "n_sets": None}
    assert parse_spec(['{"root": "/data/sbu", "folds": {"s08s01": 3}, "n_sets": null}']) == want
    assert parse_spec(["{root: /data/sbu, folds: {s08s01: 3}, n_sets: null}"]) == want
    assert parse_spec(["root=/data/sbu", "folds={s08s01: 3}", "n_sets=null"]) == want
    with pytest.raises(ConfigError, match="--spec 'root'"):
        parse_spec(["root"])


def test_groups_lists_what_the_config_runs(tmp_path: Path) -> None:
    """In the repository, ``srbp groups --dataset synthetic`` reads config/config.yaml."""
    repo = Path(__file__).parents[1]
    cfg = yaml.safe_load((repo / "config" / "config.yaml").read_text())
    n_sets = cfg["datasets"]["synthetic"]["n_sets"]
    res = subprocess.run([*SRBP, "groups", "--dataset", "synthetic"], cwd=repo,
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    assert len(res.stdout.split()) == n_sets == 10
    assert "settings from config/config.yaml" in res.stderr
    res = subprocess.run([*SRBP, "groups", "--dataset", "synthetic", "--spec", "n_sets=null"],
                         cwd=repo, capture_output=True, text=True)
    assert len(res.stdout.split()) == 21
    res = subprocess.run([*SRBP, "groups", "--dataset", "synthetic"], cwd=tmp_path,
                         capture_output=True, text=True)  # no config here: built-in defaults
    assert len(res.stdout.split()) == 21 and "built-in defaults" in res.stderr
