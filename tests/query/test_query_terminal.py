"""``srbp query`` with stdout and the log (stderr) in one pipe or file: every line whole and in
the order written, the closing JSON line last and ended by a newline (never glued to a log
line)."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} (INFO|WARNING|DEBUG) ")


def test_the_closing_json_line_is_whole_beside_the_log(library: Path, sbu_root: Path) -> None:
    """Many answers (more than a pipe's buffer), then the closing log line and the JSON."""
    caps = sorted(str(p) for p in (sbu_root / "s03s04").glob("*/*") if p.is_dir())
    res = subprocess.run([sys.executable, "-m", "srbp.cli", "query", *caps, "--library",
                          str(library), "--dataset", "sbu", "--model", "jd", "--k", "10"],
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         env={k: v for k, v in os.environ.items() if k != "PYTHONUNBUFFERED"})
    assert res.returncode == 0, res.stdout.decode()[-3000:]
    text = res.stdout.decode()
    assert text.endswith("\n")
    lines = text.splitlines()
    summaries = [line for line in lines if line.startswith("{")]
    assert len(summaries) == 1 and json.loads(summaries[0])["answered"] == len(caps)
    assert len(text) > 8192 and lines[-1] == summaries[0]
    # in the order written: every answer, then the closing log line, then the JSON line
    assert LOG_LINE.match(lines[-2]) and " answered, " in lines[-2]
    for line in lines:  # a log line starts a line, never in the middle of another one
        assert LOG_LINE.match(line) or not re.search(r"\d{4}-\d\d-\d\d \d\d:\d\d:\d\d,\d{3} ",
                                                     line), line
