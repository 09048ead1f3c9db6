"""A Dask scheduler address is checked where it enters: the config schema and the CLI options."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest
import yaml

from srbp.errors import ConfigError
from srbp.parallel import ADDRESS_PATTERN, check_address, connect

REPO = Path(__file__).resolve().parents[1]
BAD = ["tcp://127.0.0.1:8786; touch x", ":notaport", "tcp://h:notaport", "tcp://h:65536",
       "tcp://h:0", "$(touch x)", "tcp://h:8786 --x", "", "tcp://", "`id`:8786"]
GOOD = ["tcp://127.0.0.1:8786", "127.0.0.1:8786", "sched.lan", "tls://sched.lan:8786",
        "tcp://[::1]:8786", "ucx://10.0.0.5:13337", "tcp://h:65535"]


def _schema() -> dict:
    return yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())


def test_the_schema_uses_the_package_pattern() -> None:
    assert _schema()["properties"]["dask_scheduler"]["pattern"] == ADDRESS_PATTERN.pattern


@pytest.mark.parametrize("address", BAD)
def test_bad_address_is_a_schema_error(address: str) -> None:
    prop = {"type": "object", "properties": {
        "dask_scheduler": _schema()["properties"]["dask_scheduler"]}}
    with pytest.raises(jsonschema.ValidationError, match="does not match"):
        jsonschema.validate({"dask_scheduler": address}, prop)
    with pytest.raises(ConfigError, match="is not a scheduler address"):
        check_address(address)
    with pytest.raises(ConfigError, match="is not a scheduler address"):
        connect(address, timeout=0.1)  # refused before any connection attempt


@pytest.mark.parametrize("address", GOOD)
def test_good_address_passes(address: str) -> None:
    prop = {"type": "object", "properties": {
        "dask_scheduler": _schema()["properties"]["dask_scheduler"]}}
    jsonschema.validate({"dask_scheduler": address}, prop)
    jsonschema.validate({"dask_scheduler": None}, prop)
    assert check_address(address) == address


@pytest.mark.parametrize("command", [
    ["dtw", "--features", "f.parquet", "--out", "d.parquet"],
    ["features", "--frames", "f.parquet", "--out", "o.parquet", "--kind", "rp"],
])
@pytest.mark.parametrize("address", ["tcp://127.0.0.1:8786; touch x", ":notaport"])
def test_cli_option_one_line_exit_2(command: list[str], address: str, tmp_path: Path) -> None:
    res = subprocess.run([sys.executable, "-m", "srbp.cli", *command, "--scheduler", address],
                         capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert res.returncode == 2
    errors = [ln for ln in res.stderr.splitlines() if ": error: " in ln]
    assert errors == [f"srbp {command[0]}: error: argument --scheduler: {address!r} is not a "
                      "scheduler address: [tcp://]host[:port], e.g. tcp://10.0.0.5:8786"]
    assert "Traceback" not in res.stderr and not list(tmp_path.iterdir())


def test_features_still_takes_a_local_scheduler_name() -> None:
    from srbp.parallel import scheduler_choice

    assert [scheduler_choice(n) for n in ("threads", "processes", "synchronous")] == [
        "threads", "processes", "synchronous"]
