"""The study under both people protocols, as a real Snakemake run on a small synthetic set."""

from __future__ import annotations

import json

import numpy as np
import pandas as pd
import pyarrow.parquet as pq
import pytest

from srbp.dtw.store import read_manifest, read_matrix, read_permutations
from tests.studies import Workflow

pytestmark = pytest.mark.slow

BOTH = {
    "datasets": {"synthetic": {"seed": 3, "n_sets": 5, "sequences_per_class": 1,
                               "people": "unordered", "protocols": ["ordered", "unordered"]}},
    "sweeps": {"step": [0.09, 0.15], "C": [1.0], "window": []},
}


def test_both_protocols_end_to_end(workflow: Workflow) -> None:
    workflow.configure(**BOTH)
    workflow.run()
    res = workflow.path("results")
    dtw, ev, report = res / "dtw" / "synthetic", res / "eval" / "synthetic", res / "report"
    # the unordered matrix: the minimum over both person orders, the winner stored, keyed apart
    ids, Du = read_matrix(dtw / "jd.unordered")
    ids_o, Do = read_matrix(dtw / "jd")
    assert ids == ids_o and len(ids) == 40
    assert (Du <= Do * (1 + 1e-9)).all() and (Du < Do * (1 - 1e-6)).any()
    _, W, roles = read_permutations(dtw / "jd.unordered")
    assert roles == [["A", "B"], ["B", "A"]] and set(np.unique(W)) == {0, 1}
    assert read_manifest(dtw / "jd.unordered")["key"]["people"]["people"] == "unordered"
    # people in file order: the files of earlier versions (three columns, no people in the key)
    assert pq.read_schema(next((dtw / "jd").glob("*.parquet"))).names == [
        "query_id", "reference_id", "distance"]
    assert "people" not in read_manifest(dtw / "jd")["key"]
    # the evaluations record their protocol; sweeps and the step series under both
    mu = json.loads((ev / "jd+jd_vel.unordered" / "metrics.json").read_text())
    assert mu["people"] == "unordered" and "people" not in json.loads(
        (ev / "jd+jd_vel" / "metrics.json").read_text())
    assert json.loads((ev / "srbp_paper.unordered.C1" / "metrics.json").read_text())[
        "people"] == "unordered"
    fig2 = pd.read_csv(report / "figure2.csv")
    assert set(fig2["series"]) == {"synthetic / srbp_paper",
                                   "synthetic / srbp_paper, people unordered"}
    # the pre-registered selection: exactly its 4 evaluations x 2 classifiers, unordered
    pre = json.loads((ev / "selected_preregistered.json").read_text())
    assert pre["people"] == "unordered" and len(pre["candidates"]) == 8
    assert {c.split("/")[1] for c in pre["candidates"]} == {"svm_linear", "svm_rbf_dtw"}
    # the report: Table 1 side by side, Figure 3 and confusion matrices under both
    table1 = (report / "table1.md").read_text()
    assert "people unordered" in table1 and "people in file order" in table1
    for name in ("figure3_sequence_jd.unordered.png", "figure3_pose_srbp_limb.unordered.png",
                 "confusion_synthetic_jd.unordered.png", "confusion_synthetic_jd.png"):
        assert (report / name).is_file(), name
    t = pd.read_csv(report / "table1.csv")
    assert {"selected_preregistered", "jd"} <= set(t["base"])
    assert workflow.dry_run_jobs() == {}
