"""The workflow with `dask_scheduler` set: features and DTW tasks run on a real cluster."""

from __future__ import annotations

import json

import numpy as np
import pytest

from srbp.dtw.store import read_matrix
from tests.workflow.conftest import Workflow

pytestmark = pytest.mark.slow


def test_cluster_run_matches_local_run(workflow: Workflow, tmp_path) -> None:
    distributed = pytest.importorskip("distributed")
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
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                                  dashboard_address=None) as cluster:
        workflow.configure(**small, dask_scheduler=cluster.scheduler_address)
        workflow.run("eval_all")
        seen = set(cluster.scheduler.task_prefixes)
    # feature tasks (keys "srbp-features-<i>-<t>") and DTW tiles ran on the cluster's workers
    assert {"srbp", "dtw-tile"} <= seen
    log = workflow.path("results/logs/features/synthetic/srbp_limb.log").read_text()
    assert "distributed tcp://" in log
    for rep in ("jd", "srbp_limb"):
        ids_a, a = read_matrix(workflow.path(f"results/dtw/synthetic/{rep}"))
        ids_b, b = read_matrix(local.path(f"results/dtw/synthetic/{rep}"))
        assert ids_a == ids_b
        np.testing.assert_allclose(a, b, rtol=1e-12)
    m = json.loads(workflow.path("results/eval/synthetic/jd/metrics.json").read_text())
    n = json.loads(local.path("results/eval/synthetic/jd/metrics.json").read_text())
    assert m["classifiers"]["svm_linear"]["accuracy_per_fold"] == \
        n["classifiers"]["svm_linear"]["accuracy_per_fold"]
