"""``srbp query`` on a terminal shared by stdout and the log (stderr): every line whole, the
closing JSON line ended by a newline (never glued to a log line)."""

from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} (INFO|WARNING|DEBUG) ")


def test_the_closing_json_line_is_whole_beside_the_log(library: Path, sbu_root: Path) -> None:
    cap = str(sbu_root / "s03s04" / "01" / "001")
    res = subprocess.run([sys.executable, "-m", "srbp.cli", "query", cap, "--library",
                          str(library), "--dataset", "sbu", "--model", "jd", "--k", "2"],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
    assert res.returncode == 0, res.stdout.decode()[-3000:]
    text = res.stdout.decode()
    assert text.endswith("\n")
    lines = text.splitlines()
    summaries = [line for line in lines if line.startswith("{")]
    assert len(summaries) == 1 and json.loads(summaries[0])["answered"] == 1
    for line in lines:  # a log line starts a line, never in the middle of another one
        assert LOG_LINE.match(line) or not re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} ",
                                                     line), line
