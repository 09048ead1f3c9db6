"""The workflow with `dask_scheduler` set: features and DTW tasks run on a real cluster started
as the README says, with `dask scheduler` and `dask worker` processes on localhost."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import numpy as np
import pytest

from srbp.dtw.store import read_matrix
from tests.studies import Workflow

pytestmark = pytest.mark.slow


def _dask_cli() -> list[str]:
    exe = shutil.which("dask") or str(Path(sys.executable).with_name("dask"))
    if not Path(exe).exists():
        pytest.skip("the dask command is not installed")
    return [exe]


@pytest.fixture
def cluster(tmp_path: Path) -> Iterator[str]:
    """``dask scheduler`` and ``dask worker --nworkers 2 --nthreads 1``; yields the address."""
    pytest.importorskip("distributed")
    dask = _dask_cli()
    info = tmp_path / "scheduler.json"
    common = {"stdout": subprocess.DEVNULL, "stderr": subprocess.DEVNULL,
              "start_new_session": True, "cwd": tmp_path}
    procs = [subprocess.Popen([*dask, "scheduler", "--host", "127.0.0.1", "--port", "0",
                               "--no-dashboard", "--scheduler-file", str(info)], **common)]
    try:
        deadline = time.monotonic() + 60
        while not info.exists() and time.monotonic() < deadline:
            time.sleep(0.2)
        address = json.loads(info.read_text())["address"]
        procs.append(subprocess.Popen([*dask, "worker", address, "--nworkers", "2",
                                       "--nthreads", "1", "--no-dashboard",
                                       "--local-directory", str(tmp_path / "dask")], **common))
        yield address
    finally:
        for p in reversed(procs):
            os.killpg(p.pid, signal.SIGTERM)
        for p in procs:
            try:
                p.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def test_cluster_run_matches_local_run(workflow: Workflow, tmp_path, cluster: str) -> None:
    from distributed import Client

    small = {
        "datasets": {"synthetic": {"seed": 5, "n_sets": 5, "sequences_per_class": 1}},
        "features": {"jd": {"kind": "jd"}, "srbp_limb": {"kind": "srbp", "step": 0.09}},
        "representations": {"jd": {"features": ["jd"]},
                            "srbp_limb": {"features": ["srbp_limb"]}},
        "evaluation": {"classifiers": ["svm_linear"], "C_grid": [1.0],
                       "main": ["jd"], "combinations": {}},
        "sweeps": {},
        "report": {"figure3_dataset": "synthetic"},
    }
    local = Workflow(tmp_path / "local")
    local.configure(**small)
    local.run("eval_all")
    workflow.configure(**small, dask_scheduler=cluster)
    workflow.run("eval_all")
    with Client(cluster) as client:
        seen = set(client.run_on_scheduler(lambda dask_scheduler: list(
            dask_scheduler.task_prefixes)))
    # feature tasks (keys "srbp-features-<i>-<t>") and DTW tiles ran on the cluster's workers
    assert {"srbp", "dtw-tile"} <= seen
    log = workflow.path("results/logs/features/synthetic/srbp_limb.log").read_text()
    assert f"distributed {cluster}" in log
    dtw_log = workflow.path("results/logs/dtw/synthetic/jd.log").read_text()
    # the log names the scheduler; auto tiles: 40 sequences on 2 worker threads -> 3 tiles
    assert f"on distributed {cluster} (2 worker(s), 2 thread(s))" in dtw_log
    assert "3 tiles of 32 to compute" in dtw_log
    assert "1 tiles of 256 to compute" in local.path("results/logs/dtw/synthetic/jd.log"
                                                   ).read_text()
    for rep in ("jd", "srbp_limb"):
        ids_a, a = read_matrix(workflow.path(f"results/dtw/synthetic/{rep}"))
        ids_b, b = read_matrix(local.path(f"results/dtw/synthetic/{rep}"))
        assert ids_a == ids_b
        assert np.array_equal(a, b)  # another tile layout, the same bits
    m = json.loads(workflow.path("results/eval/synthetic/jd/metrics.json").read_text())
    n = json.loads(local.path("results/eval/synthetic/jd/metrics.json").read_text())
    assert m["classifiers"] == n["classifiers"]
