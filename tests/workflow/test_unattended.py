"""The scheduled run with nobody watching, through real runs of ``srbp run`` (Snakemake).

1. Quarantine: an inbox holding one capture with a NaN coordinate, one in a folder whose name
   is refused (``day1 (copy)``) and one good capture. The good one is answered; both others
   are listed with their one-line errors in the answers' metadata, ``report/summary.md`` and
   the terminal summary, and ``srbp run`` exits 3 (Snakemake 0). A second run with nothing
   changed reruns nothing and still reports them; fixing the bad file answers it next run.
2. A crash: ``kill -9`` of a running ``srbp run``'s whole process group during its DTW /
   evaluate stage leaves Snakemake's lock and incomplete outputs; ``srbp run`` then recovers
   (twice: both succeed) and the outputs are byte-identical to an uninterrupted run's; while a
   run is live, a second ``srbp run`` is refused (exit 4) and touches nothing.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from contextlib import nullcontext
from pathlib import Path

import pandas as pd
import pytest

from srbp.io.parquet import read_metadata
from tests.studies import REPO, Workflow
from tests.study.test_not_evaluated import SBU_TABLE
from tests.warm_jobs import warm_srbp
from tests.workflow.test_reproducible import _files

pytestmark = pytest.mark.slow

SRBP = str(Path(sys.executable).parent / "srbp")
#: a small synthetic library: one feature set and representation, no sweep or combination
SMALL = {
    "features": {"jd": {"kind": "jd"}},
    "representations": {"jd": {"features": ["jd"]}},
    "evaluation": {"classifiers": ["svm_linear", "nn1"], "C_grid": [0.1, 1], "main": ["jd"]},
    "sweeps": {"step": [], "C": [], "window": []},
    "report": {"figure3_representations": ["jd"]},
}


def _srbp_run(wf: Workflow, *args: str, warm: bool = True) -> subprocess.CompletedProcess:
    """``srbp run`` in the repository, on the scratch folder of ``wf`` (``warm``: its jobs'
    ``srbp`` forked from one process, :mod:`tests.warm_jobs`)."""
    with warm_srbp() if warm else nullcontext(None) as env:
        return subprocess.run([SRBP, "run", "-s", str(REPO / "Snakefile"), "--directory",
                               str(wf.workdir), "--cores", "2", *args], cwd=REPO,
                              capture_output=True, text=True, env=env)


def _capture(sbu_root: Path, to: Path, nan: bool = False) -> None:
    """An SBU capture copied to ``to/skeleton_pos.txt`` (``nan``: one coordinate NaN)."""
    to.mkdir(parents=True, exist_ok=True)
    lines = (sbu_root / "s03s04" / "04" / "001" / "skeleton_pos.txt").read_text().splitlines()
    if nan:
        cells = lines[3].split(",")
        cells[5] = "nan"
        lines[3] = ",".join(cells)
    (to / "skeleton_pos.txt").write_text("\n".join(lines) + "\n")


@pytest.mark.sbu
def test_bad_and_badly_named_captures_are_quarantined_and_the_good_one_answered(
    workflow: Workflow, sbu_root: Path
) -> None:
    box = workflow.workdir / "box"
    _capture(sbu_root, box / "day4" / "bad", nan=True)
    _capture(sbu_root, box / "day5" / "good")
    _capture(sbu_root, box / "day1 (copy)" / "good")
    workflow.configure(
        datasets={"synthetic": {"n_sets": 10, "people": "unordered", "protocols": ["ordered"]},
                  "box": {**SBU_TABLE, "root": str(box), "labelled": False,
                          "files": "{group}/{sequence}/skeleton_pos.txt"}},
        inbox={"k": 3}, **SMALL)
    first = _srbp_run(workflow)
    assert first.returncode == 3, first.stderr[-4000:]
    res = workflow.path("results")
    answers = res / "queries" / "box" / "synthetic.parquet"
    df = pd.read_parquet(answers)
    assert set(df["capture"].str.split("/").str[1]) == {"day5"} and len(df) == 3
    meta = read_metadata(answers)
    assert sorted(meta["quarantined"]) == ["day1 (copy)", "day4"]
    assert "may hold only letters" in meta["quarantined"]["day1 (copy)"]
    bad_line = meta["quarantined"]["day4"]
    assert "skeleton_pos.txt" in bad_line and "\n" not in bad_line
    summary = (res / "report" / "summary.md").read_text()
    assert "## Quarantined capture groups (2)" in summary
    assert f"- box/day4: {bad_line}" in summary and "- box/day1 (copy): " in summary
    for line in ("box/day4: ", "box/day1 (copy): "):
        assert line in first.stdout + first.stderr  # the terminal summary, srbp run's lines
    assert not (res / "features" / "box" / "jd" / "day4.parquet").exists()

    # nothing changed: nothing reruns, the quarantined groups are still reported (exit 3)
    assert workflow.dry_run_jobs() == {}
    again = _srbp_run(workflow)
    assert again.returncode == 3 and "box/day4: " in again.stderr, again.stderr[-4000:]
    assert "Nothing to be done" in again.stderr
    assert read_metadata(answers)["quarantined"] == meta["quarantined"]

    # the bad file fixed: its group is ingested and answered next run
    _capture(sbu_root, box / "day4" / "bad")
    third = _srbp_run(workflow)
    assert third.returncode == 3, third.stderr[-4000:]  # day1 (copy) is still refused
    df = pd.read_parquet(answers)
    assert set(df["capture"].str.split("/").str[1]) == {"day4", "day5"}
    assert sorted(read_metadata(answers)["quarantined"]) == ["day1 (copy)"]
    assert "- box/day4: " not in (res / "report" / "summary.md").read_text()


def _kill_during(proc: subprocess.Popen, workdir: Path, timeout: float = 900) -> None:
    """``kill -9`` of ``proc``'s process group once a DTW or evaluate job runs."""
    logs = workdir / "results" / "logs"
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout:
        if proc.poll() is not None:
            raise AssertionError("the run ended before its DTW / evaluate stage")
        if any(logs.glob("dtw/*/*.log")) or any(logs.glob("evaluate*/**/*.log")):
            time.sleep(1.0)
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            return
        time.sleep(0.2)
    raise AssertionError("no DTW / evaluate job started")


def test_kill_9_then_the_scheduled_command_recovers_and_a_live_run_is_refused(
    tmp_path: Path
) -> None:
    clean = Workflow(tmp_path / "clean")
    clean.configure(**SMALL)
    assert _srbp_run(clean).returncode == 0

    wf = Workflow(tmp_path / "killed")
    wf.configure(**SMALL)
    # cold: the kill reaches the jobs, which run in the run's process group
    proc = subprocess.Popen([SRBP, "run", "-s", str(REPO / "Snakefile"), "--directory",
                             str(wf.workdir), "--cores", "2"], cwd=REPO,
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    _kill_during(proc, wf.workdir)
    assert any((wf.workdir / ".snakemake" / "locks").glob("*.lock"))  # what a person had to fix
    plain = wf.run(check=False, warm=False)  # refused before any job
    assert plain.returncode != 0 and "cannot be locked" in plain.stderr + plain.stdout

    # while a run is live (it holds the results folder's lock), srbp run is refused
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys, time; from srbp.io.lock import hold_results_lock; "
         "hold_results_lock(sys.argv[1]); print('held', flush=True); time.sleep(600)",
         str(wf.path("results"))], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        refused = _srbp_run(wf, warm=False)
        assert refused.returncode == 4 and "refused" in refused.stderr
        assert str(holder.pid) in refused.stderr
        assert any((wf.workdir / ".snakemake" / "locks").glob("*.lock"))  # untouched
    finally:
        holder.kill()
        holder.wait()

    for _ in range(2):  # the scheduled command, twice: both succeed
        done = _srbp_run(wf)
        assert done.returncode == 0, done.stderr[-4000:]
    assert "Nothing to be done" in done.stderr
    first, second = _files(clean.path("results")), _files(wf.path("results"))
    assert set(first) == set(second)
    assert sorted(k for k in first if first[k] != second[k]) == []
