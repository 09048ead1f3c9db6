"""Every case of the reliability corpus through the real ``srbp`` command, in its own process
(forked: :mod:`tests.reliability.forked`)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from tests.reliability.corpus import Case, all_cases
from tests.reliability.forked import ForkedCli

#: the reliability corpus: the full suite runs it, ``tasks.py test --quick`` does not
pytestmark = pytest.mark.corpus

CASES = all_cases()


@pytest.fixture(scope="module")
def srbp() -> Iterator[Callable[[list[str]], subprocess.CompletedProcess]]:
    """``srbp ARGV`` in a process of its own (forked from one that imported srbp, pyarrow and
    pandas once: :mod:`tests.reliability.forked`)."""
    cli = ForkedCli(("srbp.ingest", "srbp.io.bvh", "srbp.io.parquet", "pyarrow.parquet", "pandas"))
    try:
        yield cli.run
    finally:
        cli.close()


def test_corpus_covers_every_bad_input_kind_of_the_readme() -> None:
    names = {c.id for c in CASES}
    readme_kinds = {  # README, "Bad input": each listed kind -> its case(s)
        "wrong number of values": "sbu:extra-value", "a non-numeric value": "sbu:non-numeric",
        "NaN or inf": "sbu:not-finite-nan", "an empty file": "sbu:empty-file",
        "a truncated last line": "sbu:truncated-last-line",
        "a frame number that repeats": "sbu:frame-repeats-with-other-values",
        "or goes back": "sbu:frame-goes-back",
        "a sequence folder without skeleton_pos.txt": "sbu:sequence-folder-without-file",
        "an unknown class folder": "sbu:unknown-class-folder",
        "an unreadable": "sbu:unreadable-file", "or binary file": "sbu:binary-file",
        "overflow": "sbu:overflow-1e39", "frame number beyond int32": "sbu:frame-beyond-int32",
        "BOM": "sbu:utf8-bom", "digit separators": "sbu:digit-separator",
        "a root that is a file": "sbu-root:root-is-a-file",
        "gap (repaired)": "sbu:frame-gap", "duplicate line (repaired)": "sbu:exact-duplicate-line",
        "duplicate YAML key": "topology-yaml:duplicate-key",
    }
    assert set(readme_kinds.values()) <= names, set(readme_kinds.values()) - names


def test_capture_formats_have_their_cases() -> None:
    """The capture-format issue's minimum: 12 BVH cases, 10 table and manifest cases."""
    n = {f: sum(c.format.name.startswith(f) for c in CASES) for f in ("bvh", "table")}
    assert n["bvh"] >= 12 and n["table"] >= 10, n


FORMATS = {c.format.name: c.format for c in CASES}


@pytest.mark.parametrize("fmt", list(FORMATS.values()), ids=list(FORMATS))
def test_the_undamaged_input_is_read(fmt, tmp_path: Path, srbp) -> None:
    """Each case is one defect of an input the command reads without complaint."""
    root = fmt.build(tmp_path)
    res = srbp(fmt.command(root, tmp_path / "out" / fmt.output))
    assert res.returncode == 0, res.stderr[-2000:]
    assert ": error: " not in res.stderr


@pytest.mark.parametrize("case", CASES, ids=[c.id for c in CASES])
def test_case(case: Case, tmp_path: Path, srbp) -> None:
    root = case.format.build(tmp_path)
    where = case.damage(root)
    out_dir = tmp_path / "out"
    out = out_dir / case.format.output
    res = srbp(case.format.command(root, out))
    if case.repaired:
        assert res.returncode == 0, res.stderr[-2000:]
        assert out.is_file()
        assert re.search(rf"{re.escape(str(where.path))}: repaired: .*{case.expect}", res.stderr)
        return
    if case.quarantined:
        _check_quarantined(case, where, res, out)
        _check_other(case, root, out_dir, srbp)
        return
    assert res.returncode == 2, (res.returncode, res.stderr[-2000:])
    assert "Traceback" not in res.stderr
    errors = [ln for ln in res.stderr.splitlines() if ": error: " in ln]
    assert len(errors) == 1 and res.stderr.rstrip("\n").endswith(errors[0]), res.stderr[-2000:]
    line = errors[0]
    assert len(_unworkered(line)) <= 300, line[:400]
    place = re.escape(str(where.path)) + (f":{where.line}(:[0-9]+)?" if where.line else "")
    m = re.match(rf"srbp \S+: error: {place}: ", line)  # (a YAML error adds the column)
    assert m, line
    assert re.search(case.expect, line[m.end():]), line
    assert not out.exists()
    assert not out_dir.exists() or not any(out_dir.iterdir())  # no temporary left over
    _check_other(case, root, out_dir, srbp)


def _unworkered(line: str) -> str:
    """``line`` with the scratch paths as a run without pytest-xdist names them (a worker's
    temporary folders are one level deeper: ``.../popen-gw0/...``), so that the length limits
    do not depend on how the suite is run."""
    worker = os.environ.get("PYTEST_XDIST_WORKER")
    return line.replace(f"/popen-{worker}/", "/") if worker else line


def _check_other(case: Case, root: Path, out_dir: Path,
                 srbp: Callable[[list[str]], subprocess.CompletedProcess]) -> None:
    """One bad capture does not lose the others: the format's other group still ingests."""
    if case.format.other is not None:
        other = out_dir / case.format.other_output
        res = srbp(case.format.other(root, other))
        assert res.returncode == 0, res.stderr[-2000:]
        assert other.is_file()


def _check_quarantined(case: Case, where, res: subprocess.CompletedProcess, out: Path) -> None:
    """Exit 0, the group written without the damaged file's sequence, one line naming it."""
    import pyarrow.parquet as pq

    assert res.returncode == 0, res.stderr[-2000:]
    assert "Traceback" not in res.stderr and ": error: " not in res.stderr
    lines = [ln for ln in res.stderr.splitlines() if "quarantined: " in ln]
    assert len(lines) == 1, res.stderr[-2000:]
    place = re.escape(str(where.path)) + (f":{where.line}" if where.line else "(:[0-9]+)?")
    m = re.search(rf"quarantined: {place}: ", lines[0])
    assert m, lines[0]
    assert re.search(case.expect, lines[0][m.end():]), lines[0]
    assert len(_unworkered(lines[0])) <= 400, lines[0]
    ids = set(pq.read_table(out, columns=["sequence_id"]).column(0).to_pylist())
    assert ids and not any(s.endswith("/" + where.path.stem) for s in ids), ids


def test_a_forked_command_is_what_python_m_srbp_cli_gives(srbp, tmp_path: Path) -> None:
    """The fork server's children: the exit status, stdout and stderr of a real process."""
    missing = json.dumps({"root": str(tmp_path / "nowhere")})
    for argv in (["--help"], ["ingest", "--no-such-option"],
                 ["groups", "--dataset", "sbu", "--spec", missing]):
        forked = srbp(argv)
        real = subprocess.run([sys.executable, "-m", "srbp.cli", *argv], capture_output=True,
                              text=True, timeout=120)
        assert (forked.returncode, forked.stdout, forked.stderr) == (
            real.returncode, real.stdout, real.stderr), argv
    assert srbp(["ingest", "--no-such-option"]).returncode == 2
