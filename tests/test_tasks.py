"""``tasks.py``: install progress instead of a silent pip, and a quiet ``reproduce``."""

from __future__ import annotations

import importlib.util
import sys
import time
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]

#: the marker expression of --quick
QUICK_EXPR = "not slow and not corpus"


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


def test_reproduce_prints_one_line_per_job_unless_asked(tasks, monkeypatch) -> None:
    ran = []
    monkeypatch.setattr(tasks, "ensure_venv", lambda: None)
    monkeypatch.setattr(tasks, "_run", lambda cmd, **kw: ran.append(cmd) or 0)
    tasks.reproduce(["-n"])
    assert ran[-1] == [str(tasks.BIN / "python"), "-m", "srbp.progress", "--cores", "2", "-n"]
    tasks.reproduce(["--verbose"])  # the caller chooses Snakemake's own output
    assert ran[-1] == [str(tasks.BIN / "snakemake"), "--cores", "2", "--verbose"]


def test_report_builds_the_html_report_of_the_run_its_arguments_name(
        tasks, monkeypatch, capsys) -> None:
    ran = []
    monkeypatch.setattr(tasks, "ensure_venv", lambda: None)
    monkeypatch.setattr(tasks, "_run", lambda cmd, **kw: ran.append(cmd) or 0)
    monkeypatch.setattr(tasks, "BIN", Path(sys.executable).parent)
    args = ["--configfile", "config/config.yaml", "config/cmu_pairs.yaml"]
    assert tasks.report(args) == 0
    html = "results/cmu_pairs/report/report.html"
    assert ran == [[str(tasks.BIN / "snakemake"), "--report", html, *args]]
    assert f"HTML report: {html}" in capsys.readouterr().out


def test_quick_leaves_out_the_snakemake_runs_and_the_full_suite_keeps_them(
        tasks, monkeypatch) -> None:
    ran = []
    monkeypatch.setattr(tasks, "ensure_venv", lambda: None)
    monkeypatch.setattr(tasks, "_run", lambda cmd, **kw: ran.append(cmd) or 0)
    monkeypatch.setattr(tasks.os, "cpu_count", lambda: 2)
    assert tasks.test(["--quick", "-x"]) == 0
    pytest_cmd = ran[-1]
    assert pytest_cmd[1:3] == ["-m", "pytest"] and "--quick" not in pytest_cmd
    assert pytest_cmd[3:] == ["-n", "2", "--dist", "loadgroup", "--no-loadscope-reorder", "-m",
                              QUICK_EXPR, "-x"]
    assert [c[1] for c in ran[:-1]] == ["check"]  # ruff only
    ran.clear()
    assert tasks.test([]) == 0
    assert ran[-1][3:7] == ["-n", "2", "--dist", "loadgroup"] and QUICK_EXPR not in ran[-1]
    assert [c[1:] for c in ran[:-1]] == [["check", "."], ["--check", "."], ["--lint"],
                                         ["build", "--strict", "--quiet"]]  # + mkdocs
    ran.clear()
    assert tasks.test(["-n", "0"]) == 0  # the caller's choice of workers
    assert ran[-1][3:] == ["-n", "0"]
