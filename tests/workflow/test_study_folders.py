"""Two studies run one after the other in one working folder, through the commands a user
types: ``python3 tasks.py reproduce --configfile a.yaml`` then ``srbp run --configfile b.yaml``
(another dataset, another representation). Each leaves its own complete results folder
(``results/a/``, ``results/b/``: srbp.layout.results_folder), each report folder holds only its
own run's files, the terminal shows one line per finished job with a live count (counted line by
line against the README's promise), and the HTML report command the summary prints works as
printed and builds the report into that study's folder."""

from __future__ import annotations

import hashlib
import os
import re
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest
import yaml

from tests.studies import REPO, Workflow

pytestmark = pytest.mark.slow

#: a cheap study: 40 synthetic sequences, two feature sets, no sweep
TINY = {
    "results": None,  # the default: results/<study name>
    "datasets": {"synthetic": {"seed": 3, "n_sets": 5, "protocols": ["ordered"]}},
    "features": {"jd": {"kind": "jd"}, "rp": {"kind": "rp"}},
    "representations": {"jd": {"features": ["jd"]}, "rp": {"features": ["rp"]}},
    "evaluation": {"classifiers": ["svm_linear", "nn1"], "C_grid": [1], "main": ["jd"]},
    "sweeps": {"step": [], "C": [], "window": []},
    "report": {"figure3_representations": ["jd"]},
}
#: the second study: another dataset (synthetic off), Figure 3 of another representation too
OTHER = {
    "datasets": {"synthetic": {"enabled": False},
                 "other": {"kind": "synthetic", "seed": 4, "n_sets": 5,
                           "protocols": ["ordered"]}},
    "report": {"figure3_representations": ["jd", "rp"]},
}
RULE = "=" * 72
JOB_LINE = re.compile(r"^\[ *(\d+)/(\d+)\] (\w+)( \S+)*  \d+\.\d s$")


def _fake_venv(tmp_path: Path) -> Path:
    """The test interpreter's venv as ``tasks.py``'s ``SRBP_VENV``, installed for this
    ``pyproject.toml`` (its stamp), so that ``reproduce`` installs nothing."""
    real, fake = Path(sys.prefix), tmp_path / "venv"
    fake.mkdir()
    for entry in real.iterdir():
        if entry.name != ".srbp-installed":
            (fake / entry.name).symlink_to(entry)
    stamp = hashlib.sha256((REPO / "pyproject.toml").read_bytes()).hexdigest()
    (fake / ".srbp-installed").write_text(stamp + "\n")
    return fake


def _snapshot(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.iterdir())}


def _count_against_the_promise(terminal: str, first: str | None) -> int:
    """The README's promise, line by line: ``first`` (the command ``tasks.py`` prints), the
    plan's warnings (one line each), ``N jobs to run``, one line per finished job counting
    1..N, the summary block, ``Complete log(s): …``, and nothing else. Returns N."""
    lines = terminal.splitlines()
    start, end = lines.index(RULE), len(lines) - 1 - lines[::-1].index(RULE)
    summary = lines[start - 1:end + 2]  # with its blank line before and after
    assert summary[0] == "" and summary[-1] == ""
    rest = lines[:start - 1] + lines[end + 2:]
    jobs = [m for m in map(JOB_LINE.match, rest) if m]
    total = int(jobs[-1][2])
    assert [int(m[1]) for m in jobs] == list(range(1, total + 1))
    assert {int(m[2]) for m in jobs} == {total}
    other = [line for line in rest if not JOB_LINE.match(line)]
    head = [first] if first is not None else []
    warnings = [line for line in other if "this run uses the embedded" in line]
    assert len(warnings) == 1
    assert [o for o in other if not o.startswith(("+ ", "Complete log"))] == [
        *warnings, f"{total} jobs to run"], other
    assert [o.split(" ", 1)[0] for o in other if o.startswith(("+ ", "Complete log"))] == [
        *(["+"] if head else []), "Complete"]
    if head:
        assert lines[0].startswith(head[0])
    assert len(lines) == len(head) + 1 + 1 + total + len(summary) + 1
    return total


def test_two_studies_two_folders_one_line_per_job(tmp_path: Path) -> None:
    wf = Workflow(tmp_path / "work")
    wf.configure(**TINY)
    a, b = wf.workdir / "a.yaml", wf.workdir / "b.yaml"
    a.write_text("datasets: {synthetic: {seed: 3}}\n")
    b.write_text(yaml.safe_dump(OTHER))
    # an earlier run's file in b's report folder (e.g. of b with the synthetic dataset)
    stale = wf.path("results/b/report/confusion_synthetic_jd.png")
    stale.parent.mkdir(parents=True)
    stale.write_text("an earlier run's")

    env = {**os.environ, "SRBP_VENV": str(_fake_venv(tmp_path))}
    first = subprocess.run([sys.executable, str(REPO / "tasks.py"), "reproduce", "-s",
                            str(REPO / "Snakefile"), "-d", str(wf.workdir), "--configfile",
                            str(a)], env=env, stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True)
    assert first.returncode == 0, first.stdout[-6000:]
    n_a = _count_against_the_promise(first.stdout, "+ ")
    assert "srbp: the study's results are in results/a/" in first.stdout
    report_a = wf.path("results/a/report")
    before = _snapshot(report_a)
    assert set(before) == {
        "summary.md", "table1.md", "table1.csv", "predictions.parquet", "confusion.csv",
        "confusion_synthetic_jd.png", "figure3_pose_jd.png", "figure3_sequence_jd.png",
        "figure3_ratios.csv", "figure3_ratios.json", "timings.csv"}

    second = subprocess.run([str(Path(sys.executable).parent / "srbp"), "run", "-s",
                             str(REPO / "Snakefile"), "--directory", str(wf.workdir),
                             "--cores", "2", "--configfile", str(b)],
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    assert second.returncode == 0, second.stdout[-6000:]
    assert _count_against_the_promise(second.stdout, None) == n_a  # the same jobs, b's
    assert "srbp: the study's results are in results/b/" in second.stdout
    assert _snapshot(report_a) == before  # the first study untouched
    report_b = wf.path("results/b/report")
    assert set(_snapshot(report_b)) == {
        "summary.md", "table1.md", "table1.csv", "predictions.parquet", "confusion.csv",
        "confusion_other_jd.png", "figure3_pose_jd.png", "figure3_sequence_jd.png",
        "figure3_pose_rp.png", "figure3_sequence_rp.png", "figure3_ratios.csv",
        "figure3_ratios.json", "timings.csv"}  # the stale confusion_synthetic_jd.png: gone
    assert set(pd.read_csv(report_b / "table1.csv")["dataset"]) == {"other"}
    assert set(pd.read_csv(report_a / "table1.csv")["dataset"]) == {"synthetic"}
    for config in (a, b):  # both complete
        assert wf.dry_run_jobs("--configfile", str(config)) == {}

    # the HTML report: the summary's command works as printed (from where the run started)
    hint = [line for line in second.stdout.splitlines() if "HTML report (" in line]
    assert len(hint) == 1 and "--report" in hint[0]
    command = hint[0].split(": ", 1)[1]
    # ... in a shell whose PATH has no venv (the documented set-up puts nothing on it)
    built = subprocess.run(["bash", "-c", command], capture_output=True, text=True,
                           env={**os.environ, "PATH": "/usr/bin:/bin"})
    assert built.returncode == 0, built.stderr[-4000:]
    html = report_b / "report.html"
    assert "figure3_pose_rp.png" in html.read_text()
    summary = subprocess.run([str(Path(sys.executable).parent / "srbp"), "summary",
                              "--results", str(wf.path("results/b"))],
                             capture_output=True, text=True, check=True).stdout
    assert f"  {html}  (HTML report with figures)" in summary
    other = subprocess.run([str(Path(sys.executable).parent / "srbp"), "summary",
                            "--results", str(wf.path("results/a"))],
                           capture_output=True, text=True, check=True).stdout
    assert "report.html  (HTML report" not in other  # b's report is not a's
    assert "results/a/report/report.html" in other and "a.yaml" in other  # a's command
