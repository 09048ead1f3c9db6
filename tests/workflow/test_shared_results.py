"""Two Snakemake runs (two working folders) on one results folder: the second is refused.

Snakemake's own lock is per working folder, and it deletes a job's outputs before running it,
so a second run on the same results folder would delete what the first is reading. The
workflow takes the results folder's lock when it starts executing (``onstart``,
:func:`srbp.io.lock.hold_results_lock`); a second run is refused with one message naming the
first, and a dry run is never refused.
"""

from __future__ import annotations

import shutil
import subprocess
import time
from pathlib import Path

import pytest

from srbp.dtw.store import verify_matrix
from srbp.io.lock import LockHeldError, exclusive, results_lock_target
from tests.studies import REPO, Workflow
from tests.warm_jobs import warm_srbp

pytestmark = pytest.mark.slow

SMALL = {
    "datasets": {"synthetic": {"seed": 3, "n_sets": 5, "sequences_per_class": 1}},
    "sweeps": {"step": [0.09], "C": [1.0], "window": []},
    "dtw": {"tile_size": 16, "window": None},
}


def _held(results: Path) -> bool:
    try:
        with exclusive(results_lock_target(results), wait=False):
            return False
    except LockHeldError:
        return True


def test_second_workflow_on_one_results_folder_is_refused(tmp_path: Path) -> None:
    shared = tmp_path / "shared" / "results"
    first, second = Workflow(tmp_path / "a"), Workflow(tmp_path / "b")
    for wf in (first, second):
        wf.configure(**SMALL, results=str(shared))
    cmd = [shutil.which("snakemake"), "-s", str(REPO / "Snakefile"), "--directory",
           str(first.workdir), "--cores", "2"]
    with warm_srbp() as env:  # the first run's jobs forked from one process (tests.warm_jobs)
        proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, env=env)
        try:
            deadline = time.monotonic() + 600
            while not _held(shared):
                assert proc.poll() is None, proc.stderr.read()[-4000:]
                assert time.monotonic() < deadline
                time.sleep(0.2)
            assert second.run("-n", check=True).returncode == 0  # a dry run is not refused
            res = second.run(check=False, warm=False)  # refused before any job starts
            assert res.returncode != 0
            assert "results folder is in use by another process" in res.stderr
            assert f"pid {proc.pid}" in res.stderr and str(first.workdir) in res.stderr
        finally:
            err = proc.communicate(timeout=1800)[1]
    assert proc.returncode == 0, err[-4000:]
    matrices = [p for p in (shared / "dtw" / "synthetic").iterdir() if p.is_dir()]
    assert matrices and all(verify_matrix(m) is None for m in matrices)
    assert (shared / "report" / "summary.md").is_file()
    # once the first has finished, the second may run on the folder
    assert second.run(check=False).returncode == 0
    assert all(verify_matrix(m) is None for m in matrices)
