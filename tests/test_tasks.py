"""``tasks.py``: install progress instead of a silent pip, and a quiet ``reproduce``."""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def tasks():
    spec = importlib.util.spec_from_file_location("srbp_tasks", REPO / "tasks.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_install_prints_one_line_per_package(tasks, capsys) -> None:
    fake_pip = [sys.executable, "-c", "print('Collecting numpy>=1.26'); print('  Downloading x');"
                                      "print('Successfully installed numpy-2.0')"]
    assert tasks._install_step(fake_pip, time.monotonic()) == 0
    out = capsys.readouterr().out
    assert "Collecting numpy>=1.26" in out and "Successfully installed numpy-2.0" in out
    assert "] Collecting" in out and "] Downloading" not in out  # progress, not all of pip
    failing = [sys.executable, "-c", "print('ERROR: no such package'); raise SystemExit(1)"]
    assert tasks._install_step(failing, time.monotonic()) == 1
    assert "ERROR: no such package" in capsys.readouterr().out  # full output on failure


def test_reproduce_hides_job_headers_unless_asked(tasks, monkeypatch) -> None:
    ran = []
    monkeypatch.setattr(tasks, "ensure_venv", lambda: None)
    monkeypatch.setattr(tasks, "_run", lambda cmd, **kw: ran.append(cmd) or 0)
    tasks.reproduce(["-n"])
    assert ran[-1][1:] == ["--cores", "2", "--quiet", "rules", "-n"]
    tasks.reproduce(["--verbose"])
    assert "--quiet" not in ran[-1]
